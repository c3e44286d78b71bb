# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The linters ROS 2 Python packages carry (flake8, pep257) and our file header."""

import configparser
import pathlib
import subprocess
import sys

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
def test_mypy_strict_on_the_whole_package():
    # a process of its own: mypy sets the collector's thresholds of the process it runs in
    args = [sys.executable, '-m', 'mypy', '--config-file', str(ROOT / 'setup.cfg'),
            '--no-incremental', '-p', 'roby_log_bridge']
    out = subprocess.run(args, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert out.returncode == 0, f'mypy:\n{out.stdout}{out.stderr}'
    assert 'Success' in out.stdout


@pytest.mark.linter
def test_no_module_is_exempted_from_mypy():
    """setup.cfg's [mypy] is strict for every module: no per-module section relaxes it."""
    config = configparser.ConfigParser()
    config.read(ROOT / 'setup.cfg')
    assert config.getboolean('mypy', 'strict')
    relaxed = [name for name in config.sections() if name.startswith('mypy-')]
    assert not relaxed, f'per-module mypy sections: {relaxed}'


@pytest.mark.linter
def test_every_type_ignore_says_why():
    """A ``# type: ignore`` is a claim the checker is wrong: it names the code and a reason."""
    bare = [f'{p}:{n}' for p in (ROOT / 'roby_log_bridge').rglob('*.py')
            for n, line in enumerate(p.read_text().splitlines(), 1)
            if '# type: ignore' in line and not _ignore_with_reason(line)]
    assert not bare, f'type: ignore without [code] and a reason: {bare}'


def _ignore_with_reason(line):
    rest = line.split('# type: ignore', 1)[1]
    return rest.startswith('[') and ' - ' in rest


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
