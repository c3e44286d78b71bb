# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The stubs of ``stubs/`` (setup.cfg's ``mypy_path``) hold to the message packages they type.

mypy trusts a stub: a field misspelt or mistyped there would pass every
check of the nodes and fail only when they run. So each stub class is the
runtime class of that name, each field it declares is a field of the
message with a value of the declared type, each keyword of ``__init__`` is
one of those fields with the message's own default, and each alias
(``Trigger.Request``) is the class it names. (``launch`` and ``launch_ros``
have no wheel on PyPI: their stubs are not checked here.)
"""

import array
import ast
import importlib
import pathlib

import pytest

pytestmark = pytest.mark.ros

STUBS = pathlib.Path(__file__).resolve().parents[1] / 'stubs'
MESSAGE_PACKAGES = ('builtin_interfaces', 'std_msgs', 'diagnostic_msgs', 'rosgraph_msgs',
                    'rcl_interfaces', 'std_srvs')
BUILTINS = {'int': int, 'float': float, 'str': str, 'bool': bool, 'bytes': bytes, 'list': list}


def stub_modules():
    """Return (module name, stub path) of every stub of a message package."""
    found = []
    for package in MESSAGE_PACKAGES:
        for path in sorted((STUBS / package).rglob('*.pyi')):
            parts = path.relative_to(STUBS).with_suffix('').parts
            found.append(('.'.join(parts[:-1] if parts[-1] == '__init__' else parts), path))
    return found


def stub_classes():
    return [pytest.param(module, node, id=f'{module}.{node.name}')
            for module, path in stub_modules()
            for node in ast.parse(path.read_text()).body if isinstance(node, ast.ClassDef)]


def test_every_message_package_has_its_stubs():
    assert {name.split('.')[0] for name, _ in stub_modules()} == set(MESSAGE_PACKAGES)
    assert len(stub_classes()) >= 15


def _imports(module):
    """Return {name: runtime module} of the names the stub of ``module`` imports."""
    path = dict(stub_modules())[module]
    names = {}
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.ImportFrom):
            for alias in node.names:
                names[alias.name] = node.module
    return names


def _runtime_type(module, annotation):
    """Return the class a field's annotation says its value is an instance of."""
    if isinstance(annotation, ast.Subscript):   # ClassVar[X], list[X], array.array[X]
        outer = ast.unparse(annotation.value)
        if outer == 'ClassVar':
            return _runtime_type(module, annotation.slice)
        return array.array if outer == 'array.array' else BUILTINS[outer]
    name = ast.unparse(annotation)
    if name in BUILTINS:
        return BUILTINS[name]
    return getattr(importlib.import_module(_imports(module).get(name, module)), name)


def _fields(node):
    """Return {name: annotation} of a stub class's declared fields and constants."""
    return {item.target.id: item.annotation for item in node.body
            if isinstance(item, ast.AnnAssign) and ast.unparse(item.annotation) != 'TypeAlias'}


@pytest.mark.parametrize('module,node', stub_classes())
def test_a_stub_class_holds_to_its_message(module, node):
    cls = getattr(importlib.import_module(module), node.name)
    aliases = [item for item in node.body if isinstance(item, ast.AnnAssign)
               and ast.unparse(item.annotation) == 'TypeAlias']
    if aliases:   # a service: its Request and Response are the module's classes
        for item in aliases:
            assert getattr(cls, item.target.id) is \
                getattr(importlib.import_module(module), item.value.id), item.target.id
        return
    msg = cls()
    runtime_fields = set(msg.get_fields_and_field_types())
    fields = _fields(node)
    for name, annotation in fields.items():
        constant = ast.unparse(annotation).startswith('ClassVar')
        assert constant or name in runtime_fields, f'{node.name}.{name}: no such field'
        value = getattr(cls if constant else msg, name)
        assert isinstance(value, _runtime_type(module, annotation)), \
            f'{node.name}.{name}: {value!r} is not {ast.unparse(annotation)}'
    init = next(item for item in node.body
                if isinstance(item, ast.FunctionDef) and item.name == '__init__')
    keywords = init.args.kwonlyargs
    assert {a.arg for a in keywords} == \
        {n for n, a in fields.items() if not ast.unparse(a).startswith('ClassVar')}
    for arg, default in zip(keywords, init.args.kw_defaults):
        if not (isinstance(default, ast.Constant) and default.value is Ellipsis):
            runtime = getattr(msg, arg.arg)
            given = ast.literal_eval(default)
            assert (list(runtime) == list(given) if isinstance(given, tuple)
                    else runtime == given), f'{node.name}({arg.arg}=): {given!r} != {runtime!r}'
