import numpy as np
import pytest

from snmode_drake.manifolds import get_manifold
from snmode_drake.sampling import NEAR_CUT, NEAR_EQUILIBRIUM, certificate_points, shell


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
    assert g["random"].shape == (500, 7)
    d = m.dist(g["near x_e"], xe)
    assert d.min() < 1e-9 and len(d) == 10 * len(NEAR_EQUILIBRIUM)
    dc = m.dist(g["near cut locus"], m.cut_point(xe))
    assert dc.max() < 1.1e-2 and dc.min() < 1.1e-6 and len(dc) == 10 * len(NEAR_CUT)
    for pts in g.values():
        m.check_point(pts)
    assert "near cut locus" not in certificate_points(get_manifold("SPD2"), np.eye(2), 5)
