"""The swimmer file's key table (mjswim.swimmer_keys.FILE_KEYS) is the format: the reader accepts
exactly its keys, requires exactly its required ones, fills in exactly its defaults, and the
spec classes hold the same fields.  The documentation's format page is generated from it."""

import copy
import dataclasses
import json
import re

import pytest
from conftest import CHAIN_FILE

from mjswim.errors import ParameterError
from mjswim.swimmer_keys import FILE_KEYS, REQUIRED
from mjswim.swimmers import (BendSpec, MuscleArm, PrescribedArm, SphereSpec, SpringArm,
                             SwimmerSpec, _arm_from_dict, example_names, example_path,
                             swimmer_from_dict)

# One file with every section: the tests' chain (a prescribed arm, 0.55 long at t* = 0, a
# spring, a muscle) with a damped spring and a bend.
FULL = copy.deepcopy(CHAIN_FILE)
FULL["description"] = "every key"
FULL["arms"][1]["damping"] = 0.5
FULL["bends"] = [{"spheres": [1, 2, 3], "stiffness": 1.0}]
ARM = {"prescribed": 0, "spring": 1, "muscle": 2}


def _object(data, section):
    """The object of ``data`` that ``section`` describes, and its path in error messages."""
    if section == "file":
        return data, ""
    if section == "sphere":
        return data["spheres"][1], "spheres[1]"
    if section == "bend":
        return data["bends"][0], "bends[0]"
    return data["arms"][ARM[section]], f"arms[{ARM[section]}]"


@pytest.mark.parametrize("section", sorted(FILE_KEYS))
def test_the_reader_allows_exactly_the_table_keys(section):
    names = [k.name for k in FILE_KEYS[section]]
    data = copy.deepcopy(FULL)
    obj, path = _object(data, section)
    assert sorted(obj) == sorted(names)   # the test file gives every key of the table
    swimmer_from_dict(data)
    obj["no_such_key"] = 1
    with pytest.raises(ParameterError) as err:
        swimmer_from_dict(data)
    allowed = re.search(r"allowed here: ([^)]*)\)", str(err.value)).group(1)
    assert allowed.split(", ") == names


@pytest.mark.parametrize("section", sorted(FILE_KEYS))
def test_required_keys_are_refused_when_missing_and_optional_ones_take_the_table_default(section):
    for key in FILE_KEYS[section]:
        data = copy.deepcopy(FULL)
        obj, path = _object(data, section)
        if key.required:
            del obj[key.name]
            with pytest.raises(ParameterError, match=re.escape(f"{key.name}: missing")):
                swimmer_from_dict(data)
            continue
        # An arm alone (a prescribed arm's amplitude also moves its spheres' start).
        read = ((lambda d: _arm_from_dict(_object(d, section)[0], 0).as_dict()) if section in ARM
                else (lambda d: swimmer_from_dict(d).as_dict()))
        obj[key.name] = key.default
        with_default = read(copy.deepcopy(data))
        del obj[key.name]
        assert read(data) == with_default, f"{section}.{key.name}: default is not the table's"


SPEC_CLASSES = {"file": SwimmerSpec, "sphere": SphereSpec, "prescribed": PrescribedArm,
                "spring": SpringArm, "muscle": MuscleArm, "bend": BendSpec}


@pytest.mark.parametrize("section", sorted(FILE_KEYS))
def test_the_spec_classes_hold_the_table_keys_with_its_defaults(section):
    fields = {f.name: f for f in dataclasses.fields(SPEC_CLASSES[section])}
    fields.pop("name", None)   # SwimmerSpec's name comes from the file name, not from a key
    table = {k.name: k for k in FILE_KEYS[section] if k.name != "kind"}
    assert sorted(fields) == sorted(table)
    for name, key in table.items():
        if key.required:
            assert fields[name].default is dataclasses.MISSING
        else:   # as JSON: a list key (bends) is held as a tuple
            assert json.dumps(fields[name].default) == json.dumps(key.default), name
    for key in FILE_KEYS[section]:
        assert key.type and key.unit and key.rule and (key.default is REQUIRED) == key.required


def test_every_shipped_file_uses_only_table_keys():
    sections = {"file": set(), "sphere": set(), "bend": set(), **{k: set() for k in ARM}}
    for name in example_names():
        data = json.loads(example_path(name).read_text())
        sections["file"] |= set(data)
        for s in data["spheres"]:
            sections["sphere"] |= set(s)
        for a in data["arms"]:
            sections[a["kind"]] |= set(a)
        for b in data.get("bends", []):
            sections["bend"] |= set(b)
    for section, keys in sections.items():
        assert keys <= {k.name for k in FILE_KEYS[section]}, section
