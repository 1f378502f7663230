"""What `handshake dataset` keeps as a handshake episode and how it cleans it, apart from the
extraction (dataset/extraction.py) so that the command line shows the defaults without
loading scipy."""
from dataclasses import asdict, dataclass, replace

#: The rate the frame counts and the per-frame step below are given at (NTU's Kinect v2).
REFERENCE_FPS = 30.0


@dataclass(frozen=True)
class ExtractionSettings:
    fps: float = 30.0
    #: Largest per-frame displacement of any joint a person makes (m); 0.25 m in
    #: 1/30 s is 7.5 m/s, above the fastest human hand motions while reaching.
    max_joint_step: float = 0.25
    #: Bodies listed in fewer than this share of frames are spurious detections.
    min_body_share: float = 0.5
    #: The two hands must come at least this close for a handshake (m).
    max_contact_distance: float = 0.15
    #: The approach is over once the hands are within this of their closest (m).
    contact_margin: float = 0.02
    #: Right hands this close to the closest hand pair still meet (m): a left hand
    #: occluded behind the shake can be tracked a few mm nearer than the right hands
    #: holding each other, and a palm is about 9 cm wide, so 3 cm never mistakes a
    #: left-hand shake for a right one.
    cross_hand_tolerance: float = 0.03
    #: A reach needs at least this peak hand speed (m/s).
    min_peak_speed: float = 0.3
    #: Frame counts at REFERENCE_FPS (`at_rate` turns them into the same durations).
    min_frames: int = 10
    median_window: int = 5
    savgol_window: int = 13

    def __post_init__(self):
        for name in ('fps', 'max_joint_step', 'max_contact_distance', 'contact_margin',
                     'min_peak_speed'):
            if not getattr(self, name) > 0:
                raise ValueError(f'extraction setting {name} must be > 0, got '
                                 f'{getattr(self, name)}')
        if not self.cross_hand_tolerance >= 0:
            raise ValueError(f'extraction setting cross_hand_tolerance must be >= 0, got '
                             f'{self.cross_hand_tolerance}')
        if not 0 < self.min_body_share <= 1:
            raise ValueError(f'min_body_share must be in (0, 1], got {self.min_body_share}')
        if self.savgol_window < 5 or self.savgol_window % 2 == 0 or self.median_window < 1:
            raise ValueError('savgol_window must be odd and >= 5, median_window >= 1')
        if self.min_frames < 2:
            raise ValueError(f'min_frames must be >= 2, got {self.min_frames}')

    def as_dict(self):
        return asdict(self)

    def at_rate(self, fps):
        """These settings for a recording at `fps`: the windows, the shortest episode and
        the largest step per frame kept to the same durations and speed as at 30 fps, so
        that a 15 Hz tracker or a 100 Hz motion-capture system is cut as a Kinect is."""
        scale = float(fps) / REFERENCE_FPS
        savgol = max(5, int(round(self.savgol_window * scale)))
        return replace(self, fps=float(fps),
                       max_joint_step=self.max_joint_step / scale,
                       min_frames=max(2, int(round(self.min_frames * scale))),
                       median_window=max(1, int(round(self.median_window * scale))),
                       savgol_window=savgol + (1 - savgol % 2))
