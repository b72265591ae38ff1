import numpy as np
import pytest

from snmode_drake.manifolds import get_manifold
from snmode_drake.runtime.sampling import NEAR_CUT, NEAR_EQUILIBRIUM, certificate_points, shell


@pytest.mark.parametrize("spec", ["S3", "SPD2", "R3xS3"])
def test_shells_are_at_the_requested_distance(spec):
    m = get_manifold(spec)
    c = m.random_point(rng=0)
    for r in (1e-8, 1e-3, 0.5):
        d = m.dist(shell(m, c, r, 20, rng=1), c)
        np.testing.assert_allclose(d, r, rtol=1e-6)


def test_certificate_points_cover_equilibrium_and_cut_locus():
    m = get_manifold("R3xS3")
    xe = m.random_point(rng=2)
    g = certificate_points(m, xe, 500, per_shell=10, rng=3)
    assert g["region"].shape == (500, 7)
    d = m.dist(g["near x_e"], xe)
    assert d.min() < 1e-9 and len(d) == 10 * len(NEAR_EQUILIBRIUM)
    dc = m.dist(g["near cut locus"], m.cut_point(xe))
    assert dc.max() < 1.1e-2 and dc.min() < 1.1e-6 and len(dc) == 10 * len(NEAR_CUT)
    for pts in g.values():
        m.check_point(pts)
    assert "near cut locus" not in certificate_points(get_manifold("SPD2"), np.eye(2), 5)


def test_region_points_cover_the_documented_region():
    m = get_manifold("R3xS3xSPD2")
    xe = m.random_point(rng=4, scale=0.5)
    from snmode_drake.runtime.sampling import region_points

    p = region_points(m, xe, 2000, box=0.5, spd_radius=1.5, rng=5)
    r, q, s = m.split(p)
    r_e, _, s_e = m.split(xe)
    assert np.abs(r - r_e).max() <= 0.5 and np.abs(r - r_e).max() > 0.45
    assert np.abs(np.linalg.norm(q, axis=-1) - 1).max() < 1e-12
    d = m.components[2].dist(s, np.broadcast_to(s_e, s.shape))
    assert d.max() <= 1.5 + 1e-9 and d.max() > 1.4
    m.check_point(p)
