"""Parameters several nodes declare; declared once here so names, defaults and ranges
cannot drift apart (config/handshake.yaml sets them for all nodes under `/**`)."""
from handshake_ros.control.controller_settings import ControllerSettings
from handshake_ros.control.target_blending import DEFAULT_ALPHA_S, DEFAULT_TAU_S
from handshake_ros.runtimes.port import ParameterSpec

ROBOT = ParameterSpec('robot', 'pepper', 'Robot profile: a name in config/robots (pepper, '
                      'elenoide, romeo, ...) or a path to a profile YAML.')
MODEL_DIR = ParameterSpec('model_dir', '', 'Folder with hand_predictor.npz and '
                          'reach_promp.npz; empty takes the shipped models.')
ALPHA = ParameterSpec('alpha_s', DEFAULT_ALPHA_S, 'Target blending: time after the onset '
                      'at which the tracked hand takes over from the prediction.',
                      minimum=0.0, maximum=5.0)
TAU = ParameterSpec('tau_s', DEFAULT_TAU_S, 'Target blending: width of the switch.',
                    minimum=1e-3, maximum=5.0)
ONSET_DISTANCE = ParameterSpec('onset_distance_m', ControllerSettings.onset_distance,
                               "How far the partner's hand must leave its rest to count "
                               'as a motion onset.', minimum=0.005, maximum=0.5)
HELD_OUT_START = ParameterSpec('held_out_start', ControllerSettings.held_out_start,
                               "Start the reach when the partner's right hand is held out "
                               'in front, towards the robot, and still, even if no motion '
                               'onset was seen (a reach the detector missed).')
LOST_AFTER = ParameterSpec('partner_lost_s', 0.5, 'A gap this long in the skeleton stream '
                           'ends the interaction.', minimum=0.01, maximum=60.0)
INTERACTION_TIMEOUT = ParameterSpec('interaction_timeout_s', 6.0, 'An interaction ends '
                                    "this long after the partner's motion onset.",
                                    minimum=0.5, maximum=600.0)
WARN_PERIOD = ParameterSpec('warn_period_s', 2.0, 'At most one warning per reason this '
                            'often.', minimum=0.0, maximum=3600.0)
INTERACTION = (LOST_AFTER, INTERACTION_TIMEOUT)
