"""Model folders, read without torch: where a folder is, its member files, their language and maps.

``law_nav.checkpoint`` loads the files themselves; what only needs names and metadata is here, so
that processes that run no model (``law-nav demo``, ``record``) do not import torch.
"""
from pathlib import Path

from law_nav_sim.world import CORPUS_WORLDS


class ModelError(RuntimeError):
    """A model folder or file that cannot be used."""


def package_folders():
    """Where shipped files live: the installed share/law_nav (if installed), then the checkout."""
    folders = []
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        try:
            folders.append(Path(get_package_share_directory('law_nav')))
        except (PackageNotFoundError, OSError, ValueError):   # not installed, AMENT_PREFIX_PATH unset
            pass
    except ImportError:
        pass
    return folders + [Path(__file__).resolve().parents[1]]


def model_folder(folder):
    """``folder`` if it exists, else the same relative path where the package ships it.

    ``models/vdev`` from any working directory is the installed share/law_nav/models/vdev (or the
    source checkout's), if that exists.
    """
    path = Path(folder)
    if path.exists() or path.is_absolute():
        return path
    return next((base / path for base in package_folders() if (base / path).exists()), path)


def member_files(folder):
    """The ``member-*.pt`` files of ``folder`` (``model_folder``), in order; ModelError if none."""
    path = model_folder(folder)
    if not path.is_dir():
        raise ModelError(f'model folder {folder} does not exist')
    files = sorted(path.glob('member-*.pt'))
    if not files:
        raise ModelError(f'no member-*.pt model files in {folder}')
    return files


def lang_of(meta):
    """The instruction language in a member's meta: 'en' unless it says otherwise."""
    return meta.get('lang', 'en') if isinstance(meta, dict) else 'en'


def training_maps(meta, maps=tuple(CORPUS_WORLDS)):
    """Say which corpus maps a model was trained on, from its files' ``meta``.

    The default protocol trains on all three maps, so no map is held out; vdev and vtest hold
    one out (``held_out``), the one a test on that map needs.
    """
    protocol, held_out = meta.get('protocol'), meta.get('held_out')
    if protocol is None:
        return 'training maps not recorded'
    if held_out is None:
        return (f'trained on all three maps ({", ".join(maps)}; protocol {protocol}): no map is '
                'held out; for a map the model never saw use model:=models/vdev/<map>')
    seen = ' and '.join(m for m in maps if m != held_out)
    return f'trained on {seen}; map {held_out} held out (protocol {protocol})'
