# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Helper: does our JSON say what expected.json's typed form (Roby's own reading) says."""

import codecs
import re

# the tags of our canonical form that Roby's last-resort {"_class": name} stands for
_CLASS_OF = {'_object': None, '_struct': None, '_userdef': None, '_usermarshal': None,
             '_data': None, '_user_class': None,
             '_default_argument': 'Roby::DefaultArgument',
             '_delayed_argument': 'Roby::DelayedArgumentFromObject'}


_DUMP = re.compile(r'Roby::DRoby::V5::(.*)Dumper::DRoby')


def class_of(ours):
    """
    Return the Ruby class name our canonical form gives a value, or None.

    A dump Roby's PlanRebuilder turns into an object (``Roby::DRoby::V5::
    Queries::TaskMatcherDumper::DRoby``) stands for that object's class
    (``Roby::Queries::TaskMatcher``).
    """
    for tag, name in _CLASS_OF.items():
        if tag in ours:
            name = name or ours[tag]
            dump = _DUMP.fullmatch(name)
            return f'Roby::{dump.group(1)}' if dump else name
    return None


def text_of(ours):
    """Return the text of a String in our canonical form."""
    return ours['_str'] if isinstance(ours, dict) and '_str' in ours else ours


def same(ours, theirs, path='$'):
    """
    Return None when our JSON says what expected.json's typed form says, else where not.

    Where Roby's form carries less than ours (a class by name only, a Time
    without its zone), only what it carries is compared.
    """
    if isinstance(theirs, dict):
        if not isinstance(ours, dict):
            return f'{path}: {ours!r:.100} != {theirs!r:.100}'
        if '_class' in theirs:
            ok = class_of(ours) == theirs['_class']
        elif '_module' in theirs:   # a model, a class, or a constant Roby dumps as X::DRoby
            ok = theirs['_module'] in (ours.get('_module'), ours.get('_model'),
                                       ours.get('_object', '').removesuffix('::DRoby'))
        elif '_time' in theirs:
            ok = all(ours.get(k) == v for k, v in theirs.items())
        elif '_regexp' in theirs:   # Roby's form gives the source as text
            ok = text_of(ours.get('_regexp')) == theirs['_regexp'] \
                and ours.get('options') == theirs['options']
        elif '_bytes_hex' in theirs and '_str' in ours:
            # Roby's form gives bytes for text not valid as UTF-8; ours, the text
            ok = ours['encoding'] == theirs['encoding'] and codecs.encode(
                ours['_str'], ours['encoding']).hex() == theirs['_bytes_hex']
        else:
            if set(ours) != set(theirs):
                return f'{path}: keys {sorted(ours)} != {sorted(theirs)}'
            for key in theirs:
                diff = same(ours[key], theirs[key], f'{path}.{key}')
                if diff:
                    return diff
            return None
        return None if ok else f'{path}: {ours!r:.200} != {theirs!r:.200}'
    if isinstance(theirs, list):
        if not isinstance(ours, list) or len(ours) != len(theirs):
            return f'{path}: {ours!r:.200} != {theirs!r:.200}'
        for i, (a, b) in enumerate(zip(ours, theirs)):
            diff = same(a, b, f'{path}[{i}]')
            if diff:
                return diff
        return None
    if type(ours) is not type(theirs) or ours != theirs:
        return f'{path}: {ours!r:.200} != {theirs!r:.200}'
    return None


def readers_own_default(name, value, log):
    """
    Tell whether Roby's reader alone gave a task this argument: not the log.

    Roby rebuilds a task of a model it defines itself (``Roby::Actions::Task``)
    with its own definition, whose default arguments then show up as
    ``default(...)``: reading a 2022 log, today's Roby adds ``job_name``, an
    argument that the log, written before it existed, never names.
    """
    return isinstance(value, dict) and value.get('_class') == 'Roby::DefaultArgument' \
        and name.encode() not in log
