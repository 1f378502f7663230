"""How the reaching controller is set up, kept apart from the controller
(control/reaching_controller.py) so that the command line can show the settings and
methods without loading the kinematics."""
from dataclasses import dataclass
import math

from handshake_ros.control.target_blending import DEFAULT_ALPHA_S, DEFAULT_TAU_S

#: The reaching methods: the paper's (ProMP, LSTM prediction blended into the tracked hand)
#: and two baselines (control/reaching_controller.py).
METHODS = ('promp_lstm', 'promp_tracked', 'straight_line')


@dataclass(frozen=True)
class ControllerSettings:
    expected_duration: float = 32 / 30.0   # s, median reach of the paper's data
    alpha: float = DEFAULT_ALPHA_S
    tau: float = DEFAULT_TAU_S
    frame_period: float = 1 / 30.0         # s between skeleton frames
    horizon: int = 5                       # future points in each command
    state_variance: float = 1e-4           # rad^2, current joint state observation
    target_variance: float = 1e-6          # m^2, Sigma_x of the IK (1 mm)
    #: How closely the trajectory's final posture keeps to the IK solution (rad^2): the
    #: joint-space conditioning observes the solution with this variance, not with the
    #: solution's Laplace covariance, which holds the ProMP's prior a second time.
    goal_variance_floor: float = 1e-5
    #: The paper's goal observation: the IK solution with its Laplace covariance (plus
    #: goal_variance_floor). It counts the ProMP's prior twice (the IK's prior is the
    #: ProMP's final posture) and leaves the final posture between the solution and the
    #: prior's mean: Pepper's hand stayed 1-2 cm off a still partner's.
    laplace_goal: bool = False
    #: How far off (m, one standard deviation) the predicted final hand is when a reach
    #: starts, falling linearly to 0 when it is due: the IK's Sigma_x adds its square to
    #: target_variance (promp_lstm only), so that an early prediction moves the arm
    #: about as much as it deserves. 0.15 m follows the LSTM's held-out error after
    #: 25/50/75 % observed (0.11/0.08/0.03 m synthetic, 0.12/0.12/0.05 m real).
    prediction_sd: float = 0.15
    onset_distance: float = 0.03           # m
    #: A hand held out and still starts the reach even without a motion onset (given
    #: the partner's joints; control/held_out_hand.py).
    held_out_start: bool = True
    #: Advance the phase at least as far as the partner's hand has come towards the
    #: target, the predicted final hand blended into the tracked one (through the
    #: inverse minimum-jerk profile); needs a prediction.
    progress_phase: bool = True
    #: IK iterations per frame. The IK is warm-started from the last frame's solution, so
    #: a slowly moving target is tracked with few and a far one converges over frames
    #: (8: the closed-loop errors of 30, at a fraction of the cost).
    ik_iterations: int = 8
    #: Before an onset (after an interaction, say) the arm goes back to the profile's
    #: rest posture at this fraction of its velocity limits; 0 holds it where it is.
    rest_return_speed: float = 0.25
    #: Time the rest of the reach within the velocity limits, so that a robot too slow
    #: for the nominal timing somewhere makes up for it beforehand
    #: (control/time_scaling.py); False keeps the nominal timing.
    velocity_timing: bool = True
    #: Bound the IK to the postures the arm can get to in the time left at its velocity
    #: limits (control/reachable_bounds.py); False bounds it by the joint limits alone.
    reachable_bounds: bool = True
    #: Plan from the posture last commanded for now while the measured arm is within this
    #: of it on every joint (rad); beyond it (or with 0) plan from the measured state.
    command_tracking_tolerance: float = 0.35
    #: Command each posture this much earlier (s): the delay plus the time constant of
    #: an arm that lags its commands (a profile's `actuator`); 0 for an ideal servo.
    actuator_lead_s: float = 0.0

    def __post_init__(self):
        for name in ('expected_duration', 'tau', 'frame_period', 'state_variance',
                     'target_variance', 'goal_variance_floor', 'onset_distance'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'controller setting {name} must be a finite number > 0, '
                                 f'got {value}')
        if self.horizon < 1:
            raise ValueError(f'controller horizon must be >= 1, got {self.horizon}')
        if not 0.0 <= self.rest_return_speed <= 1.0:
            raise ValueError(f'controller rest_return_speed must be in [0, 1], got '
                             f'{self.rest_return_speed}')
        if self.ik_iterations < 1:
            raise ValueError(f'controller ik_iterations must be >= 1, got {self.ik_iterations}')
        if not (math.isfinite(self.prediction_sd) and 0.0 <= self.prediction_sd <= 1.0):
            raise ValueError(f'controller setting prediction_sd must be in [0, 1] m, got '
                             f'{self.prediction_sd}')
        for name in ('command_tracking_tolerance', 'actuator_lead_s'):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 2.0):
                raise ValueError(f'controller setting {name} must be in [0, 2], got {value}')
