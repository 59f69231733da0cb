"""The C++ library's layout shows its parts, and their dependencies point one way.

plugin/src/README.md lists the rooms in dependency order; a room's sources and the public
headers it owns may include headers of the rooms before it only. A public header `X.h` belongs to
the room holding `X.cpp`, or to the room whose README names it.
"""
import re

from conftest import ROOT

SRC = ROOT / "plugin" / "src"
INCLUDE = ROOT / "plugin" / "include" / "vo2sim"
INCLUDE_RE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def rooms():
    text = (SRC / "README.md").read_text()
    listed = re.findall(r"^\d+\. \[(\w+)\]", text.split("<!-- rooms -->", 1)[1], re.M)
    assert listed, "plugin/src/README.md lists no rooms"
    return listed


def header_rooms():
    """Public header name -> room."""
    owner = {}
    for room in rooms():
        for cpp in (SRC / room).glob("*.cpp"):
            if (INCLUDE / (cpp.stem + ".h")).exists():
                owner[cpp.stem + ".h"] = room
        readme = (SRC / room / "README.md").read_text()
        for line in readme.splitlines():
            if line.startswith("Public headers without a source file"):
                for h in re.findall(r"`([\w.]+\.h)`", line):
                    assert h not in owner, f"{h} is claimed by {owner[h]} and {room}"
                    owner[h] = room
    return owner


def test_every_source_lives_in_a_listed_room_with_a_readme():
    listed = set(rooms())
    folders = {p.name for p in SRC.iterdir() if p.is_dir()}
    assert folders == listed
    assert not [p.name for p in SRC.iterdir() if p.is_file() and p.suffix in (".cpp", ".h")]
    for room in listed:
        assert len((SRC / room / "README.md").read_text().split()) > 20, room


def test_every_public_header_belongs_to_exactly_one_room():
    owner = header_rooms()
    public = {p.name for p in INCLUDE.glob("*.h")}
    assert public - set(owner) == set(), "public headers without a room"
    assert set(owner) - public == set(), "rooms claim headers that do not exist"


def _includes(path):
    return INCLUDE_RE.findall(path.read_text())


def _room_of_include(inc, owner):
    if inc.startswith("vo2sim/"):
        return owner[inc.split("/", 1)[1]]
    room = inc.split("/", 1)[0]
    assert "/" in inc and (SRC / inc).exists(), f"internal include {inc!r} must be 'room/File.h'"
    return room


def violations(files, owner):
    """Includes in (path, room) files that point to a room above their own."""
    order = {r: i for i, r in enumerate(rooms())}
    bad = []
    for path, room in files:
        for inc in _includes(path):
            if not (inc.startswith("vo2sim/") or "/" in inc):
                continue  # a header next to the file, or a system-style quoted include
            target = _room_of_include(inc, owner)
            if order[target] > order[room]:
                bad.append(f"{path.name} ({room}) includes {inc} ({target})")
    return bad


def test_no_room_includes_a_room_above_it():
    owner = header_rooms()
    files = [(p, p.parent.name) for p in SRC.glob("*/*") if p.suffix in (".cpp", ".h")]
    files += [(INCLUDE / h, r) for h, r in owner.items()]
    assert len(files) > 60
    bad = violations(files, owner)
    assert not bad, "\n".join(bad)


def test_the_check_catches_an_upward_include(tmp_path):
    """The rule is not vacuous: a muscle source including the knee's system, or a numerics
    source including an internal task-level header, is reported."""
    owner = header_rooms()
    up = tmp_path / "Up.cpp"
    up.write_text('#include "vo2sim/KneeExtensionSystem.h"\n#include "numerics/CvodeSolver.h"\n')
    assert violations([(up, "muscle")], owner) == ["Up.cpp (muscle) includes vo2sim/KneeExtensionSystem.h (knee)"]
    assert violations([(up, "task")], owner) == []
