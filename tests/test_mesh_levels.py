"""Mesh levels relative to the boom (meshes/boom_mesh.py): the paper's counts for the paper's boom,
the same resolution (cells per section height, cell aspect ratio, the zone at A1) on any other boom."""
import pytest

from problem.boom import PAPER, ProblemError
from meshes import boom_mesh
from meshes.boom_mesh import level_cells


def test_the_paper_levels_are_the_papers_counts_for_the_papers_boom():
    # uniform: round(2 L / (1.19 h)) = 131 cells at k = 1, 30 of them on A1-A2 (round(131 |A1A2| / L));
    # the zone at A1 (h / 2 = 0.05 m, 0.84 of a 0.0597 m cell, so in place of one) holds 6 k cells
    assert [level_cells(lv, PAPER) for lv in ("coarse", "paper", "fine")] == [(136, 2, 2), (272, 4, 4), (408, 6, 6)]
    assert level_cells("paper") == (272, 4, 4)                  # the default boom is the paper's
    assert boom_mesh.axial_cells("paper", PAPER) == [(0.0, 0.05, 12), (0.05, 1.791, 58), (1.791, 7.791, 202)]
    # without the zone, the paper level is the paper's ABAQUS count: 262 x 4 x 4 = 4192 cells
    assert (58 + 2 + 202) * 4 * 4 == 4192


@pytest.mark.parametrize("changes", [dict(length=12.0, height=0.3, width=0.2, pin_distance=2.5, hinge_offset=0.5),
                                     dict(length=30.0, height=0.1, width=0.3, pin_distance=5.0),
                                     dict(length=3.0, height=0.25, width=0.25, pin_distance=1.0)])
def test_a_level_means_the_same_resolution_on_any_boom(changes):
    boom = PAPER.with_(**changes)
    base = level_cells("coarse", boom)
    for level, k in boom_mesh.LEVELS.items():
        nx, ny, nz = level_cells(level, boom)
        assert (nx, ny, nz) == tuple(k * n for n in base)       # cell size proportional to 1 / k
        assert ny == k * boom_mesh.CELLS_PER_HEIGHT
        (_, zone, n_zone), (_, x2, n1), (_, length, n2) = boom_mesh.axial_cells(level, boom)
        assert zone == boom_mesh.A1_ZONE * boom.height and n_zone == k * boom_mesh.A1_ZONE_CELLS
        assert nx == n_zone + n1 + n2 and length == boom.length
        for cell in ((x2 - zone) / n1, (length - x2) / n2):    # outside the zone: the aspect up to rounding
            assert abs(cell / (boom.height / ny) / boom_mesh.CELL_ASPECT - 1) <= 0.1
        # even; cells ~ square across
        assert nz % 2 == 0 and abs(boom.width / nz - boom.height / ny) <= boom.height / ny
    # the same boom scaled up has the same cell counts
    assert level_cells("paper", boom) == level_cells("paper", boom.with_(**{k: 2 * v for k, v in changes.items()}))


def test_an_unknown_level_is_refused():
    with pytest.raises(ProblemError, match="unknown mesh level 'finest'"):
        level_cells("finest")


def test_the_shipped_example_campaign_loads_and_its_levels_follow_its_boom():
    from verify.campaign import load_campaign
    from verify.cache import ROOT
    c = load_campaign(ROOT / "verify" / "campaigns" / "example-12m-boom.toml")
    assert (c.boom.length, c.boom.height, c.boom.width) == (12.0, 0.3, 0.2)
    cells = [level_cells(lv, c.boom) for lv in c.solid_levels]
    assert cells == [(72, 2, 2), (144, 4, 4), (216, 6, 6)]           # as docs/usage.md says
    for level, (_, ny, _) in zip(c.solid_levels, cells):           # outside the zone at A1: the family's aspect
        (_, zone, _), (_, x2, n1), (_, length, n2) = boom_mesh.axial_cells(level, c.boom)
        assert abs((length - zone) / (n1 + n2) / (c.boom.height / ny) - boom_mesh.CELL_ASPECT) < 0.02
    quick = load_campaign(ROOT / "verify" / "campaigns" / "example-12m-boom.toml", quick=True)
    assert quick.solid_levels == ("coarse", "paper") and quick.dynamic.t_end == 6.0


def test_the_box_example_campaign_loads_and_its_wall_check_needs_a_box(tmp_path):
    from verify.campaign import load_campaign
    from verify.cache import ROOT
    from verify.config import CampaignError
    path = ROOT / "verify" / "campaigns" / "example-box-boom.toml"
    c = load_campaign(path)
    assert c.boom.section == "box" and (c.boom.web_thickness, c.boom.flange_thickness) == (0.006, 0.010)
    assert c.check_walls and c.angles_deg[-1] == 75.0 and c.tip_masses == (0.0, 500.0)
    # the levels (meshes/boom_mesh.py, as the campaign file says): 2 cells through each wall, 2 k across the
    # webs' and the flanges' inner faces, 55 k along the boom (6 k of them in the zone at A1)
    assert [level_cells(lv, c.boom) for lv in c.solid_levels] == [(55, 6, 6), (110, 8, 8), (165, 10, 10)]
    text = path.read_text()
    for change, message in ((('section = "box"', 'section = "rectangle"'), "applies to section"),
                            (("check_walls = true", "check_walls = 1"), "check_walls: must be true or false"),
                            (("web_thickness = 0.006", "web_thickness = 0.16"), "walls meet")):
        bad = tmp_path / "bad.toml"
        bad.write_text(text.replace(*change, 1))
        with pytest.raises(CampaignError, match=message):
            load_campaign(bad)
    rect = tmp_path / "rect.toml"
    rect.write_text(text.replace('section = "box"', 'section = "rectangle"').replace("web_thickness = 0.006", "")
                    .replace("flange_thickness = 0.010", ""))
    with pytest.raises(CampaignError, match="check_walls = true needs"):
        load_campaign(rect)


def test_a_cached_mesh_that_was_changed_is_generated_again(tmp_path, monkeypatch):
    """Issue 32, 13: a cached .msh whose nodes were shifted (its SHA-256 no longer the one written beside
    it) is not used: mesh_file makes it anew, and a mesh without its digest file likewise."""
    from meshes import boom_mesh
    monkeypatch.setattr(boom_mesh, "CACHE", tmp_path)
    path = boom_mesh.mesh_file("coarse", boom_mesh.PAPER, half=True)
    original = path.read_bytes()
    assert boom_mesh.intact(path)
    text = original.decode()
    start = text.index("$Nodes")
    shifted = text[:start] + text[start:].replace(".5", ".6", 3)        # a few coordinates moved
    path.write_text(shifted)
    assert not boom_mesh.intact(path)
    assert boom_mesh.mesh_file("coarse", boom_mesh.PAPER, half=True) == path and path.read_bytes() == original
    boom_mesh.digest_file(path).unlink()
    assert not boom_mesh.intact(path)
    boom_mesh.mesh_file("coarse", boom_mesh.PAPER, half=True)
    assert boom_mesh.intact(path) and path.read_bytes() == original
