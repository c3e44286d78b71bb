# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Command-line options of the node sub-commands, as ``--ros-args`` parameters."""

import sys
from typing import Iterable, Mapping, Optional, Sequence, TYPE_CHECKING, Union

if TYPE_CHECKING:   # argparse is loaded with the sub-commands (see __init__), rclpy by the nodes
    import argparse

    from rcl_interfaces.msg import ParameterDescriptor

ROS_ARGS = '--ros-args'

# the value of a ``-p name:=value`` (None: the option was not given)
Param = Union[str, int, float, bool, None]


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """
    Return (our arguments, the ROS arguments) of a command line.

    As rcl reads them: from ``--ros-args`` up to a ``--`` that ends them (or
    the end); what follows a ``--`` is ours again.
    """
    ours: list[str] = []
    ros: list[str] = []
    inside = False
    for arg in argv:
        if arg == ROS_ARGS:
            inside = True
        elif inside and arg == '--':
            inside = False
            ros.append(arg)
            continue
        (ros if inside else ours).append(arg)
    return ours, ros


def yaml_string(text: str) -> str:
    """
    Return text as a double-quoted YAML string (a ``-p name:=value`` value).

    Every character but printable ASCII is escaped: rcl reads the value as
    YAML, where a single-quoted string folds a newline into a space.
    ValueError if text is no Unicode string (a file name that is not UTF-8):
    a ROS string parameter cannot hold it.
    """
    try:
        text.encode('utf-8')
    except UnicodeEncodeError:
        raise ValueError(f'{text!r} is not valid UTF-8: a ROS string parameter cannot '
                         'hold it') from None
    return '"' + ''.join(_yaml_char(c) for c in text) + '"'


def _yaml_char(c: str) -> str:
    if c in '"\\':
        return '\\' + c
    if ' ' <= c <= '~':
        return c
    code = ord(c)
    return f'\\x{code:02x}' if code < 0x100 else \
        f'\\u{code:04x}' if code < 0x10000 else f'\\U{code:08x}'


def _yaml_value(value: Param) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(value)
    return str(value)


def ros_parameters(params: Mapping[str, Param]) -> list[str]:
    """Return ``--ros-args -p name:=value ...`` for the parameters that are not None."""
    out = [ROS_ARGS]
    for key, value in params.items():
        if value is not None:
            out += ['-p', f'{key}:={_yaml_value(value)}']
    return out


def node_arguments(theirs: Sequence[str], ours: Sequence[str]) -> list[str]:
    """
    Return the node's arguments: the user's ``--ros-args``, then the options' own.

    rcl lets a later assignment of a parameter win over an earlier one: an
    option given on the command line wins over a ``--params-file`` (a copy of
    config/*.yaml sets ``log_file: ''``), and the options left out keep the
    file's values.
    """
    if theirs and theirs[-1] != '--':
        theirs = [*theirs, '--']   # end the user's --ros-args before ours begin
    return [*theirs, *ours]


def check_options(params: Mapping[str, Param],
                  table: Iterable[tuple[str, object, 'ParameterDescriptor']],
                  options: Mapping[str, str]) -> None:
    """
    Check the options given against the node's parameter ranges, before ROS starts.

    ``params``: {parameter: value or None}; ``table``: the node's
    ``(name, default, descriptor)``; ``options``: {parameter: option}. A
    value out of range is a ValueError naming the option in one plain
    sentence, as is a float that rcl cannot read back (a subnormal number:
    its ``strtod`` refuses it, the parameter would arrive as a string).
    """
    from ..ros.common import out_of_range, shown
    descriptors = {name: desc for name, _, desc in table}
    for name, option in options.items():
        value = params.get(name)
        if value is None:
            continue
        if isinstance(value, float) and value != 0 and abs(value) < sys.float_info.min:
            raise ValueError(f'{option} {shown(value)} is nearer to 0 than a ROS parameter '
                             f'can hold (0, or at least {sys.float_info.min!r})')
        why: Optional[str] = out_of_range(descriptors[name], value)
        if why is not None:
            raise ValueError(f'{option} {why}')


def _string_array(names: Iterable[str]) -> str:
    return '[' + ','.join(yaml_string(t) for t in names) + ']'


def add_contract_options(p: 'argparse.ArgumentParser', doing: str) -> None:
    """Add the options of the contract parameters (prefix, topic selection, QoS)."""
    p.add_argument('--prefix', help='topic prefix (default /roby)')
    p.add_argument('--topics', nargs='+', metavar='T', help='only these topics')
    p.add_argument('--exclude-topics', nargs='+', metavar='T', help='not these topics')
    p.add_argument('-e', '--regex', metavar='REGEX',
                   help='only the topics whose full name matches REGEX (re.search)')
    p.add_argument('--qos-profile-overrides-path', metavar='FILE',
                   help='QoS policies per topic (the YAML of ros2 bag play)')
    p.add_argument('--wait-for-subscribers', type=int, metavar='N',
                   help=f'wait for N subscribers on <prefix>/events before {doing}')
    p.add_argument('--discovery-wait', type=float, metavar='S',
                   help=f'before {doing}, wait up to S seconds for DDS discovery to match '
                        'the subscribers that already run (default 3.5; 0: no wait; '
                        'with --wait-for-subscribers: that wait instead)')
    p.add_argument('-q', '--quiet', action='store_true', default=None,
                   help='no start line, discovery line nor end summary')


# the contract options that set a ranged parameter: {parameter: option}
CONTRACT_RANGED = {'wait_for_subscribers': '--wait-for-subscribers',
                   'discovery_wait': '--discovery-wait'}


def contract_parameters(args: 'argparse.Namespace') -> dict[str, Param]:
    """Return the parameters of the contract options given."""
    prefix: Optional[str] = args.prefix
    topics: Optional[list[str]] = args.topics
    exclude: Optional[list[str]] = args.exclude_topics
    regex: Optional[str] = args.regex
    qos: Optional[str] = args.qos_profile_overrides_path
    subscribers: Optional[int] = args.wait_for_subscribers
    discovery_wait: Optional[float] = args.discovery_wait
    quiet: Optional[bool] = args.quiet
    return {
        'topic_prefix': None if prefix is None else yaml_string(prefix),
        'topics': _string_array(topics) if topics else None,
        'exclude_topics': _string_array(exclude) if exclude else None,
        'topics_regex': None if regex is None else yaml_string(regex),
        'qos_profile_overrides_path': None if qos is None else yaml_string(qos),
        'wait_for_subscribers': subscribers,
        'discovery_wait': discovery_wait, 'quiet': quiet}
