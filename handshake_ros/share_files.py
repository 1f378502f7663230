"""Where the installed data live (models/, config/, urdf/): the source tree (pip -e), the
data_files of a plain pip install (<prefix>/share/handshake_ros) or the colcon/ament share."""
from pathlib import Path
import sys

PREDICTOR_FILE = 'hand_predictor.npz'
PROMP_FILE = 'reach_promp.npz'
_SOURCE_ROOT = Path(__file__).resolve().parents[1]
_PREFIX_ROOT = Path(sys.prefix) / 'share' / 'handshake_ros'


def share_path(folder):
    """The installed `folder` (e.g. 'models'): the first of those roots that has it."""
    # package.xml marks our own source tree (not some other site-packages/<folder>).
    if (_SOURCE_ROOT / 'package.xml').is_file() and (_SOURCE_ROOT / folder).is_dir():
        return _SOURCE_ROOT / folder
    if (_PREFIX_ROOT / folder).is_dir():
        return _PREFIX_ROOT / folder
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError as error:
        raise FileNotFoundError(f'no {folder}/: neither {_SOURCE_ROOT / folder} nor '
                                f'{_PREFIX_ROOT / folder} exists, and ament_index_python is '
                                f'not installed') from error
    return Path(get_package_share_directory('handshake_ros')) / folder


def default_model_dir():
    return share_path('models')


def available_profiles():
    """The shipped robot profiles by name (config/robots/NAME.yaml)."""
    return sorted(p.stem for p in (share_path('config') / 'robots').glob('*.yaml'))


def chosen_profiles(values, option='--robot', default=('all',)):
    """Profile names from repeated option values, each a name, a comma list or `all` (the
    shipped profiles), in the order given and each once; none given: `default`."""
    names = []
    for value in values or default:
        for name in (part.strip() for part in value.split(',')):
            if not name:
                raise ValueError(f'{option} {value!r}: an empty name')
            names.extend(available_profiles() if name == 'all' else [name])
    return list(dict.fromkeys(names))
