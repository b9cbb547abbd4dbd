"""A DMG file's checked arrays kept in the cache folder (dmgplan.dmg.parsed) give the parsed DMG to the bit.

Oracle: the document parsed from its JSON (``DMG.from_dict`` of ``json.loads`` of the file), another
code path that never looks at the cache.
"""

from __future__ import annotations

import json
import os

import numpy as np

from dmgplan.dmg import parsed
from dmgplan.dmg.graph import DMG

ARRAYS = parsed.ARRAYS


def _same(a: DMG, b: DMG) -> None:
    for name in ARRAYS:
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), name
    assert a.labels == b.labels
    assert a.meta == b.meta
    assert a.identity() == b.identity()


def _entries() -> list:
    folder = parsed.cache_dir() / "dmg-fields"
    return sorted(folder.iterdir()) if folder.is_dir() else []


def test_a_second_read_comes_from_the_cache_and_is_the_parsed_dmg(dmg5, tmp_path):
    path = dmg5.save(tmp_path / "d.dmg.json")
    assert path.stat().st_size > parsed.MIN_BYTES
    oracle = DMG.from_dict(json.loads(path.read_text()))
    first = DMG.load(path)
    assert len(_entries()) == 1
    second = DMG.load(path)
    _same(first, oracle)
    _same(second, oracle)


def test_an_edited_file_is_parsed_again(dmg5, tmp_path):
    path = dmg5.save(tmp_path / "d.dmg.json")
    DMG.load(path)
    doc = json.loads(path.read_text())
    doc["nodes"][0]["width"] = 0.0123
    path.write_text(json.dumps(doc))
    again = DMG.load(path)
    assert again.widths[0] == 0.0123
    assert len(_entries()) == 2
    _same(again, DMG.from_dict(doc))


def test_a_damaged_entry_is_parsed_again_and_replaced(dmg5, tmp_path):
    path = dmg5.save(tmp_path / "d.dmg.json")
    DMG.load(path)
    (entry,) = _entries()
    entry.write_bytes(b"not a zip file")
    _same(DMG.load(path), DMG.from_dict(json.loads(path.read_text())))
    assert parsed.load_fields(entry.stem) is not None


def test_an_unwritable_cache_folder_still_reads(dmg5, tmp_path, monkeypatch):
    path = dmg5.save(tmp_path / "d.dmg.json")
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setenv("DMGPLAN_CACHE", str(blocker / "cache"))  # a folder below a file cannot exist
    _same(DMG.load(path), DMG.from_dict(json.loads(path.read_text())))
    assert not (blocker / "cache").exists() and os.path.isfile(blocker)


def test_a_small_file_is_parsed_every_time(dmg10, tmp_path, monkeypatch):
    path = dmg10.save(tmp_path / "small.dmg.json")
    monkeypatch.setattr(parsed, "MIN_BYTES", path.stat().st_size + 1)
    _same(DMG.load(path), DMG.from_dict(json.loads(path.read_text())))
    assert _entries() == []
