"""gallery.png drawn as the members finish: the same picture as drawn at once, whatever the order."""
from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tipcli.cli import app
from tipcli.sweep.command import _GalleryInBackground
from tipcli.sweep.design import Member
from tipcli.sweep.report import Gallery, write_gallery
from tipcli.sweep.worker import read_member

ROOT = Path(__file__).resolve().parent.parent
FIG8 = ROOT / "scenarios" / "fig8.toml"
runner = CliRunner()


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A sweep of three members (one of them failed) and their records."""
    out = tmp_path_factory.mktemp("gallery") / "sweep"
    res = runner.invoke(app, ["sweep", str(FIG8), "--out", str(out), "--grid",
                              "wall.flow_coupling=0.3,0.5,1.5", "--set", "numerics.points=21", "--set",
                              "stop.t_end=0.3", "--workers", "1", "--progress", "none", "--no-plots"])
    assert res.exit_code == 3, res.output  # the third member's value is refused
    plan = json.loads((out / "sweep.json").read_text())
    members = [Member(m["id"], m["parameters"], m["overrides"], m.get("error")) for m in plan["members"]]
    records = {m.id: read_member(out / "members" / m.id) or {"status": "failed"} for m in members}
    assert [records[m.id]["status"] for m in members] == ["completed", "completed", "failed"]
    return out, members, records, ["wall.flow_coupling"]


def test_the_sweep_writes_the_gallery_it_drew_while_the_members_ran(finished, tmp_path):
    out, members, records, keys = finished
    once = write_gallery(tmp_path / "once.png", members, records, keys, out / "members", "fig8")
    assert once.read_bytes() == (out / "gallery.png").read_bytes()


@pytest.mark.parametrize("order", [(0, 1, 2), (2, 0, 1), (1,)])
def test_members_added_in_any_order_give_the_picture_drawn_at_once(finished, tmp_path, order):
    out, members, records, keys = finished
    once = write_gallery(tmp_path / "once.png", members, records, keys, out / "members", "fig8")
    gallery = Gallery(members, keys, out / "members", "fig8")
    gallery.prepare(warm_up=True)
    for i in order:  # the members not added are added by finish
        gallery.add(members[i].id, records[members[i].id])
    piece = gallery.finish(tmp_path / "piece.png", records)
    assert piece.read_bytes() == once.read_bytes()


def test_a_member_whose_record_changed_is_drawn_again(finished, tmp_path):
    out, members, records, keys = finished
    gallery = Gallery(members, keys, out / "members", "fig8")
    gallery.prepare()
    gallery.add(members[0].id, {**records[members[0].id], "status": "interrupted"})
    piece = gallery.finish(tmp_path / "piece.png", records)
    once = write_gallery(tmp_path / "once.png", members, records, keys, out / "members", "fig8")
    assert piece.read_bytes() == once.read_bytes()


def test_the_background_gallery_says_what_failed_when_it_is_written(finished, tmp_path, monkeypatch):
    out, members, records, keys = finished

    def broken(self, warm_up=False):
        raise RuntimeError("no figure today")

    monkeypatch.setattr(Gallery, "prepare", broken)
    background = _GalleryInBackground(members, keys, out / "members", "fig8", {})
    with pytest.raises(RuntimeError, match="no figure today"):
        background.finish(tmp_path / "never.png", records)
    assert not (tmp_path / "never.png").exists()
