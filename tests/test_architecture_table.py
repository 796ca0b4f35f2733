"""ARCHITECTURE.md's table of packages matches the folders: one row per package folder (sub-packages
included), and every module of a folder named in its row."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("rheology", "dem", "continuum", "cohesive")


def table_rows() -> dict[str, set[str]]:
    """Package folder -> the names written in backticks in its row."""
    text = (ROOT / "ARCHITECTURE.md").read_text()
    return {m.group(1): set(re.findall(r"`(\w+)`", m.group(2)))
            for m in re.finditer(r"^\| `([\w/]+)` \| (.*) \|$", text, re.M)}


def package_folders() -> list[str]:
    folders = []
    for package in PACKAGES:
        folders += sorted(p.parent.relative_to(ROOT).as_posix() for p in (ROOT / package).rglob("__init__.py"))
    return folders


def test_every_package_folder_has_a_row_and_every_row_a_folder():
    assert set(table_rows()) == set(package_folders())


def test_every_module_is_named_in_its_folders_row():
    rows = table_rows()
    missing = {folder: sorted(p.stem for p in (ROOT / folder).glob("*.py")
                              if p.stem != "__init__" and p.stem not in rows.get(folder, set()))
               for folder in package_folders()}
    assert {folder: names for folder, names in missing.items() if names} == {}
