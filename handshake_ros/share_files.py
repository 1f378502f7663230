"""Where the shipped models live: the source tree's models/ (pip -e), the data_files of a
plain pip install (<prefix>/share/handshake_ros/models) or the colcon/ament share."""
from pathlib import Path
import sys

PREDICTOR_FILE = 'hand_predictor.pt'
PROMP_FILE = 'reach_promp.npz'
_SOURCE_MODELS = Path(__file__).resolve().parents[1] / 'models'
_PREFIX_MODELS = Path(sys.prefix) / 'share' / 'handshake_ros' / 'models'


def default_model_dir():
    """The first of those folders that exists."""
    for folder in (_SOURCE_MODELS, _PREFIX_MODELS):
        if folder.is_dir():
            return folder
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError as error:
        raise FileNotFoundError(f'no shipped models: neither {_SOURCE_MODELS} nor '
                                f'{_PREFIX_MODELS} exists, and ament_index_python is not '
                                f'installed') from error
    return Path(get_package_share_directory('handshake_ros')) / 'models'
