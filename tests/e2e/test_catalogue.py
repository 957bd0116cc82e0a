"""The technique catalogue's data files: every file loads and validates, and a bad file is
refused with the file and the field named."""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

import pytest

from server import catalogue
from server.catalogue import CatalogueError, load, load_technique
from server.catalogue.geometry import GENERATE
from server.catalogue.schema import IndexFile, ReferencesFile, TechniqueFile

ROOT = Path(catalogue.__file__).parent
TECHNIQUE_FILES = sorted((ROOT / "techniques").glob("*.toml"))


def test_every_data_file_is_a_valid_toml_of_its_schema() -> None:
    assert len(TECHNIQUE_FILES) == len(catalogue.TECHNIQUES) >= 19
    for path in TECHNIQUE_FILES:
        TechniqueFile.model_validate(tomllib.loads(path.read_text(encoding="utf-8")))
    IndexFile.model_validate(tomllib.loads((ROOT / "index.toml").read_text(encoding="utf-8")))
    refs = tomllib.loads((ROOT / "references.toml").read_text(encoding="utf-8"))
    ReferencesFile.model_validate(refs)


def test_the_catalogue_loads_whole_and_in_index_order() -> None:
    cat = load(ROOT)
    assert cat == catalogue.CATALOGUE
    index = tomllib.loads((ROOT / "index.toml").read_text(encoding="utf-8"))
    assert [t.slug for t in cat.techniques] == index["techniques"]
    assert {p.stem for p in TECHNIQUE_FILES} == set(index["techniques"])
    for t in cat.techniques:
        assert t.keywords_en and t.keywords_it and t.example and t.parameters and t.sources
        # Generated point lists are resolved: no marker survives in a call.
        for call in (*t.example, *t.fallback):
            assert GENERATE not in repr(call.args), (t.slug, call.tool)
    families = {q[0] for q in cat.opening}
    assert {t.family for t in cat.techniques} <= families
    assert all(s in {t.slug for t in cat.techniques} for q in cat.opening for s in q[2])


def test_the_wheel_declares_the_data_files() -> None:
    pyproject = tomllib.loads((ROOT.parents[1] / "pyproject.toml").read_text(encoding="utf-8"))
    globs = pyproject["tool"]["setuptools"]["package-data"]["server.catalogue"]
    assert {"*.toml", "techniques/*.toml"} <= set(globs)


# --- refusals ------------------------------------------------------------------------------------


@pytest.fixture
def copy(tmp_path: Path) -> Path:
    """A private copy of the catalogue's data folder, to break."""
    dst = tmp_path / "catalogue"
    shutil.copytree(ROOT, dst, ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    assert load(dst).techniques == catalogue.TECHNIQUES
    return dst


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text(encoding="utf-8")
    assert old in text, old
    path.write_text(text.replace(old, new, 1), encoding="utf-8")


def _refused(root: Path) -> CatalogueError:
    with pytest.raises(CatalogueError) as info:
        load(root)
    return info.value


def test_an_unknown_key_is_refused_naming_file_and_field(copy: Path) -> None:
    path = copy / "techniques" / "tropism.toml"
    _edit(path, 'family = "influences"\n', 'family = "influences"\nfamly = "spine"\n')
    err = _refused(copy)
    assert err.file == str(path) and err.field == "famly"
    assert str(err).startswith(str(path)) and "famly: unknown field" in str(err)


def test_an_unknown_key_deep_in_a_file_is_refused(copy: Path) -> None:
    path = copy / "techniques" / "plexus.toml"
    _edit(path, 'name = "d_max"\n', 'name = "d_max"\nunits = "m"\n')
    err = _refused(copy)
    assert err.file == str(path) and err.field == "parameters.0.units"


def test_a_missing_field_is_refused_naming_file_and_field(copy: Path) -> None:
    path = copy / "techniques" / "voronoi.toml"
    text = path.read_text(encoding="utf-8")
    path.write_text(text.replace("title = ", "# title = ", 1), encoding="utf-8")
    err = _refused(copy)
    assert err.file == str(path) and err.field == "title"
    assert "voronoi.toml: title: Field required" in str(err)


def test_a_bad_value_a_bad_reference_and_a_bad_generator_are_refused(copy: Path) -> None:
    path = copy / "techniques" / "double-helix.toml"
    _edit(path, 'family = "spine"', 'family = "tree"')
    assert _refused(copy).field == "family"
    _edit(path, 'family = "tree"', 'family = "spine"')
    _edit(path, '{ ref = "watson-crick-1953" }', '{ ref = "watson-1953" }')
    err = _refused(copy)
    assert err.file == str(path) and err.field == "sources.1.ref" and "watson-1953" in str(err)
    _edit(path, '{ ref = "watson-1953" }', '{ ref = "watson-crick-1953" }')
    _edit(path, '"$generate" = "helix_spine", samples', '"$generate" = "helix_spine", sample')
    err = _refused(copy)
    assert err.file == str(path) and err.field == "fallback.0.args.spine"
    _edit(path, '"$generate" = "helix_spine", sample', '"$generate" = "helix", samples')
    err = _refused(copy)
    assert err.field == "fallback.0.args.spine" and "unknown generator 'helix'" in str(err)


def test_a_file_that_is_not_toml_is_refused_naming_it(copy: Path) -> None:
    path = copy / "techniques" / "delaunay.toml"
    path.write_text('title = "unterminated\n', encoding="utf-8")
    err = _refused(copy)
    assert err.file == str(path) and err.field is None and "TOML" in str(err)


def test_the_index_and_the_files_must_agree(copy: Path) -> None:
    extra = copy / "techniques" / "spare.toml"
    shutil.copy(copy / "techniques" / "plexus.toml", extra)
    err = _refused(copy)
    assert err.file == str(copy / "index.toml") and err.field == "techniques"
    assert "spare" in str(err)
    extra.unlink()
    (copy / "techniques" / "plexus.toml").unlink()
    assert "no file techniques/<slug>.toml for: plexus" in str(_refused(copy))


def test_one_file_loads_alone(copy: Path) -> None:
    refs = {"facts": "FACTS.md", "wang-2008": "Wang 2008"}
    t = load_technique(copy / "techniques" / "rotation-minimizing-frames.toml", refs)
    assert t.slug == "rotation-minimizing-frames" and t.sources[0] == "Wang 2008"
    assert t.sources[2].startswith("FACTS.md: at 32 samples/turn")
    assert len(t.example[0].args["spine"]) == 96
