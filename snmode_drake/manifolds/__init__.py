"""Riemannian manifolds: ``R^n``, ``S^n`` (unit quaternions for n = 3), ``SPD(n)`` and products.

``get_manifold`` turns a spec string into a manifold: ``"R3"``, ``"S3"``, ``"SPD2"``,
``"R3xS3"`` (a product; ``×`` works too) and ``"(R3xS3)^9"`` (a power).
"""

from __future__ import annotations

import re

from snmode_drake.manifolds.base import Manifold
from snmode_drake.manifolds.euclidean import Euclidean
from snmode_drake.manifolds.product import Product, power
from snmode_drake.manifolds.spd import SPD
from snmode_drake.manifolds.sphere import Sphere

__all__ = ["SPD", "Euclidean", "Manifold", "Product", "Sphere", "get_manifold", "power"]

_ATOM = re.compile(r"^(R|S|SPD)(\d+)$")
_SPEC_HELP = "expected e.g. 'R3', 'S3', 'SPD2', 'R3xS3' or '(R3xS3)^9'"


def get_manifold(spec: str | Manifold) -> Manifold:
    """The manifold named by ``spec`` (a manifold is returned as is). Raises ValueError for an
    unknown name."""
    if isinstance(spec, Manifold):
        return spec
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"manifold: {spec!r} is not a manifold spec ({_SPEC_HELP})")
    text = spec.replace(" ", "").replace("×", "x")
    try:
        m = _parse_product(text)
    except ValueError as e:
        raise ValueError(f"manifold: unknown manifold {spec!r}: {e} ({_SPEC_HELP})") from None
    return m


def _parse_product(text: str) -> Manifold:
    factors = _split_top(text, "x")
    ms = [_parse_factor(f) for f in factors]
    if len(ms) == 1:
        return ms[0]
    return Product(ms)


def _parse_factor(text: str) -> Manifold:
    m = re.fullmatch(r"(.+)\^(\d+)", text)
    if m and _balanced(m.group(1)):
        base = _parse_factor(m.group(1))
        k = int(m.group(2))
        if k < 1:
            raise ValueError("exponent must be >= 1")
        return power(base, k)
    if text.startswith("(") and text.endswith(")") and _balanced(text[1:-1]):
        return _parse_product(text[1:-1])
    a = _ATOM.match(text)
    if not a:
        raise ValueError(f"cannot parse {text!r}")
    kind, n = a.group(1), int(a.group(2))
    if n < 1:
        raise ValueError(f"dimension of {text!r} must be >= 1")
    return {"R": Euclidean, "S": Sphere, "SPD": SPD}[kind](n)


def _balanced(text: str) -> bool:
    depth = 0
    for ch in text:
        depth += ch == "("
        depth -= ch == ")"
        if depth < 0:
            return False
    return depth == 0


def _split_top(text: str, sep: str) -> list[str]:
    parts, depth, cur = [], 0, ""
    for ch in text:
        depth += ch == "("
        depth -= ch == ")"
        if ch == sep and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    parts.append(cur)
    if any(not p for p in parts):
        raise ValueError(f"empty factor in {text!r}")
    return parts
