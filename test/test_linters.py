# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The linters ROS 2 Python packages carry (flake8, pep257) and our file header."""

import pathlib

from ament_flake8.main import main_with_errors
from ament_pep257.main import main as pep257_main
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PATHS = [str(ROOT / 'roby_log_bridge'), str(ROOT / 'test'), str(ROOT / 'setup.py'),
         str(ROOT / 'msg_defs'), str(ROOT / 'launch'),
         str(ROOT / 'bench')]
COPYRIGHT = '# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.'


@pytest.mark.linter
def test_flake8():
    rc, errors = main_with_errors(argv=PATHS)
    assert rc == 0, f'{len(errors)} flake8 errors:\n' + '\n'.join(errors)


@pytest.mark.linter
def test_pep257():
    assert pep257_main(argv=PATHS) == 0, 'pep257 errors (see output)'


@pytest.mark.linter
def test_every_source_file_names_its_license():
    """Our own header rule (ament_copyright has no PyPI wheel, so it is not used)."""
    files = [p for base in PATHS for p in
             (pathlib.Path(base).rglob('*.py') if pathlib.Path(base).is_dir()
              else [pathlib.Path(base)])]
    assert len(files) > 10
    missing = [str(p) for p in files if not p.read_text().startswith(COPYRIGHT)]
    assert not missing, f'files without the copyright line: {missing}'
    assert (ROOT / 'LICENSE').read_text().startswith('BSD 3-Clause License')
