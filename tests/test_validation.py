"""The pydantic adapter: a schema's first error as one line, FILE:LINE: key.path: reason."""

from typing import Annotated, ClassVar

import pytest
from pydantic import Field, model_validator

from sonargrid_cli.errors import InputError
from sonargrid_cli.validation import Schema, fail, validate
from sonargrid_cli.yamlfile import parse_yaml


class Leg(Schema):
    what: ClassVar[str] = "leg"
    length_m: Annotated[float, Field(gt=0)]
    lit: bool = True


class Trip(Schema):
    what: ClassVar[str] = "trip"
    name: str = "trip"
    legs: Annotated[list[Leg], Field(min_length=1)]
    via: str | Leg | None = None

    @model_validator(mode="after")
    def _short(self):
        if len(self.legs) > 2:
            raise fail("at most 2 legs", "legs", 2)
        return self


@pytest.mark.parametrize("text, message", [
    ("name: t\nlegs:\n  - {length_m: 1}\n  - {length_m: -2}\n",
     "t.yaml:4: legs[1].length_m: must be > 0 (got -2)"),
    ("legs:\n  - {length_m: 1, lenght_m: 2}\n",
     "t.yaml:2: legs[0].lenght_m: unknown leg key (did you mean 'length_m'?) (known: length_m, lit)"),
    ("legz: []\n", "t.yaml:1: legz: unknown trip key (did you mean 'legs'?) (known: legs, name, via)"),
    ("legs:\n  - {length_m: far}\n", "t.yaml:2: legs[0].length_m: expected a number (got 'far')"),
    ("legs:\n  - {length_m: 1, lit: 1}\n", "t.yaml:2: legs[0].lit: expected true or false (got 1)"),
    ("legs:\n  - {lit: false}\n", "t.yaml:2: legs[0]: missing the key 'length_m'"),
    ("name: t\nlegs: []\n", "t.yaml:2: legs: must not be empty (got [])"),
    ("legs: [{length_m: 1}, {length_m: 1},\n       {length_m: 1}]\n", "t.yaml:2: legs[2]: at most 2 legs"),
    # a union: the member that got furthest into the value speaks
    ("legs: [{length_m: 1}]\nvia:\n  length_m: 0\n", "t.yaml:3: via.length_m: must be > 0 (got 0)"),
    ("- 1\n", "t.yaml: a trip file must be a YAML mapping (got [1])"),
])
def test_a_schema_error_is_one_line_with_file_line_key_and_reason(text, message):
    with pytest.raises(InputError) as err:
        validate(Trip, parse_yaml(text, "t.yaml"))
    assert str(err.value) == message


def test_a_valid_document_gives_the_model():
    trip = validate(Trip, parse_yaml("legs: [{length_m: 2}]\n", "t.yaml"))
    assert trip.legs[0].length_m == 2.0 and trip.legs[0].lit and trip.name == "trip"


@pytest.mark.parametrize("name, ok", [("paper", True), ("run.1_b-2", True), ("7", True), (".", False),
                                      ("..", False), (".hidden", False), ("-rf", False), ("_tmp", False),
                                      ("a/b", False), ("", False), (3, False)])
def test_a_directory_name_has_no_path_and_hides_nothing(name, ok):
    """The one check a sweep's, a study's and a case's directory name pass (validation.directory_name)."""
    from pydantic_core import PydanticCustomError

    from sonargrid_cli.validation import directory_name

    if ok:
        assert directory_name(name) == name
    else:
        with pytest.raises(PydanticCustomError, match="must be a directory name"):
            directory_name(name)
