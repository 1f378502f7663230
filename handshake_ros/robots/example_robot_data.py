"""URDFs of the `example-robot-data` PyPI package (data under cmeel.prefix/share)."""
from importlib import metadata
from pathlib import Path


def example_robot_urdf(relative):
    """Path of e.g. 'romeo_description/urdf/romeo_small.urdf' inside example-robot-data."""
    try:
        dist = metadata.distribution('example-robot-data')
    except metadata.PackageNotFoundError as error:
        raise FileNotFoundError('example-robot-data is not installed '
                                '(pip install example-robot-data)') from error
    root = Path(dist.locate_file('cmeel.prefix/share/example-robot-data/robots'))
    path = root / relative
    if not path.is_file():
        raise FileNotFoundError(f'example-robot-data has no {relative} (looked in {root})')
    return path
