"""Every model file is well-formed XML that standard tools can read (namespaces declared)."""

import xml.etree.ElementTree as ET

import pytest

from iropro_drake.paths import MODELS_DIR

DRAKE_NAMESPACE = "http://drake.mit.edu"
MODEL_FILES = sorted(
    p for pattern in ("*.urdf", "*.sdf", "*.xml") for p in MODELS_DIR.rglob(pattern)
)


def test_there_are_model_files():
    assert {p.suffix for p in MODEL_FILES} == {".urdf", ".sdf"}


@pytest.mark.parametrize("path", MODEL_FILES, ids=lambda p: p.name)
def test_model_file_parses_with_a_standard_xml_parser(path):
    root = ET.parse(path).getroot()  # raises "unbound prefix" for an undeclared drake:
    assert root.tag in ("robot", "sdf")
    drake_tags = [e.tag for e in root.iter() if e.tag.startswith("{")]
    assert all(tag.startswith(f"{{{DRAKE_NAMESPACE}}}") for tag in drake_tags), drake_tags
