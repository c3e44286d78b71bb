# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Recognising an earlier bag, the only thing ``convert --overwrite`` replaces.

An earlier bag is a directory that holds a rosbag2 ``metadata.yaml`` and the
storage files it lists, and nothing else; or a single storage file of the
chosen storage (an MCAP file, a rosbag2 sqlite3 database).
"""

import os
import pathlib
import sqlite3
import stat

from ruamel.yaml import YAML, YAMLError

from ..output_path import OutputKind

_MAGIC = {'mcap': b'\x89MCAP0\r\n', 'sqlite3': b'SQLite format 3\x00'}
_SQLITE_TABLES = {'topics', 'messages'}   # every rosbag2 sqlite3 database has them


def bag_output(storage):
    """Return the OutputKind of a bag written with ``storage``."""
    return OutputKind('bag', lambda path: not_a_bag(path, storage))


def not_a_bag(path: pathlib.Path, storage: str):
    """Return None when ``path`` is an earlier bag, else why it is not one."""
    try:
        st = os.lstat(path)
        if stat.S_ISDIR(st.st_mode):
            return _not_a_bag_directory(path)
        if stat.S_ISREG(st.st_mode):
            return _not_a_bag_file(path, storage)
    except OSError as exc:
        return f'cannot be read: {exc.strerror}'
    return 'neither a directory nor a regular file'


def _not_a_bag_directory(path):
    entries = set(os.listdir(path))
    if 'metadata.yaml' not in entries:
        return 'a directory without metadata.yaml'
    try:
        info = YAML(typ='safe').load((path / 'metadata.yaml').read_text('utf-8'))
        files = info['rosbag2_bagfile_information']['relative_file_paths']
    except (YAMLError, UnicodeDecodeError, KeyError, TypeError):
        return "its metadata.yaml is not a rosbag2 bag's"
    if not isinstance(files, list) or not all(
            isinstance(f, str) and f not in ('', '.', '..') and os.path.basename(f) == f
            for f in files):
        return "its metadata.yaml is not a rosbag2 bag's"
    others = sorted(entries - {'metadata.yaml', *files})
    if others:
        more = ', ...' if len(others) > 3 else ''
        return f"it holds files that are not the bag's: {', '.join(others[:3])}{more}"
    for name in sorted(entries):
        if not stat.S_ISREG(os.lstat(path / name).st_mode):
            return f'{name} is not a regular file'
    return None


def _not_a_bag_file(path, storage):
    with open(path, 'rb') as io:
        head = io.read(len(_MAGIC[storage]))
    if head != _MAGIC[storage]:
        return f'a file that is not a {storage} bag file'
    if storage == 'sqlite3':
        try:
            db = sqlite3.connect(f'{path.as_uri()}?mode=ro', uri=True)
            try:
                tables = {row[0] for row in db.execute(
                    "SELECT name FROM sqlite_master WHERE type = 'table'")}
            finally:
                db.close()
        except sqlite3.Error:
            tables = set()
        if not _SQLITE_TABLES <= tables:
            return 'an sqlite3 database that is not a rosbag2 bag'
    return None
