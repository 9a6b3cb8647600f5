"""Choosing the visibility representation against an error budget (docs/cooker.md,
"Representation selection").

A candidate is raw order N (N² coefficients per texel), PCA with M components of order N,
or none (no visibility: drawn unshadowed). Each is judged by the error its visibility adds
to the shading, against the Monte Carlo ground truth with exact visibility
(prt.ground_truth), at sample points of each mesh, under each validation lighting:

    S(x, n)  = 1/π ∫ L(ω) V(x, ω) [n_g·ω > 0] max(n·ω, 0) dω           (truth)
    S̃(x, n) = 1/π ∫ L(ω) Ṽ(x, ω) max(n·ω, 0) dω = 1/π Σ_{i<N²} ṽ_i G_i(n),
    G(n)     = M_L h(n),   (M_L)_ik = Σ_j Γ_ijk L_j

with Ṽ the candidate's visibility (the reference bake at order 8 truncated to N, or
reconstructed from its PCA, rounded as stored; none: Ṽ = 1), h the clamped cosine to
order 8 (bands l <= 7) and the lighting projected at order 15 with its sun unwindowed, so
that G_i (i < 64) is the exact projection of L·h (the bands of y_i y_k stop at 14). The
lighting and the cosine are thus (nearly) exact on both sides: what differs is the
visibility, and e measures what the representation costs, not the runtime's own
truncations of the lighting (order N + N_H - 1, the sun windowed) and of the cosine (N_H),
which are the same whatever is stored and which docs/accuracy.md measures against the same
ground truth. A candidate's error on a mesh is the relative RMSE of the luminance over the
mesh's samples with the ground truth's own noise removed (E[d²] = error² + σ², so Σσ² is
subtracted, as docs/accuracy.md does),

    e = sqrt(max(Σ (S̃ - S)² - Σ σ², 0) / Σ S²),

and the worst over the validation lightings (its "total"). Part of it no candidate can
remove: detail finer than a texel (a thin rail's shadow on the ground, a post narrower than
a texel), the bake's ray noise, ringing left at order 8. So the budget bounds the
representation's share, the error beyond the mesh's most accurate candidate, taken as
independent of that floor (errors add in quadrature):

    e_added = sqrt(max(e² - e_best², 0)).

The reference is the ground truth, not the
order-8 bake: SH visibility converges slowly (open ground's shading still moves 5-10%
between orders 7 and 8, and order 8 is 3% off the truth there), so a distance from order 8
would mostly measure ringing, and "none", exact on open ground, would look wrong.

Samples: points drawn uniformly by area on each mesh's triangles (seeded), each read from
the lightmap bilinearly at its lightmap UV as the renderer reads it, shaded with its
interpolated geometric normal and four normals tilted NORMAL_TILT_DEGREES about it (the
spread that normal maps give). Truncation and PCA reconstruction are linear, so applying
them to the bilinear samples equals sampling the candidate's texels (float16 rounding
aside, applied to the samples).

Costs: bytes per lightmap texel as the bundle stores them (four float16 or float32 values
per layer: raw order N uses ceil(N²/4) layers, PCA M uses ceil(M/4)); among candidates of
equal bytes the one the frame-cost model (frame_cost.py, calibrated by prt-bench frame)
draws faster wins, then the one with fewer coefficients to shade (a smaller order, raw
before PCA).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..bundle import PagedArray
from ..sh import MAX_VISIBILITY_ORDER, MIN_VISIBILITY_ORDER, clamped_cosine_zonal, sh_product_matrix, zonal_rotate

REFERENCE_ORDER = MAX_VISIBILITY_ORDER  # the bake the candidates are cut from
LIGHTING_ORDER = 15                      # 2 x 8 - 1: every band of y_i y_k for i, k < 64
NORMAL_TILT_DEGREES = 25.0
SAMPLES_PER_MESH = 128                   # points; x 5 normals
TRUTH_SAMPLES = 128                      # Monte Carlo samples per point of the ground truth
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709: the sky's and the probes' primaries


@dataclass(frozen=True)
class Candidate:
    kind: str          # "raw", "pca", "cpca" or "none"
    order: int         # N (0 for none)
    components: int    # M for PCA and CPCA, N² for raw, 0 for none
    clusters: int = 1  # CPCA: clusters, each with its own mean and M-vector basis

    def values(self) -> int:
        return {"raw": self.order * self.order, "pca": self.components, "cpca": self.components, "none": 0}[self.kind]

    def bytes_per_texel(self, value_bytes: int = 2) -> int:
        """As stored: four values a layer; CPCA adds a one-byte cluster number per texel."""
        return 4 * value_bytes * math.ceil(self.values() / 4) + (self.kind == "cpca")

    def label(self) -> str:
        if self.kind == "none":
            return "none"
        if self.kind == "raw":
            return f"raw order {self.order}"
        if self.kind == "cpca":
            return f"CPCA {self.clusters} x {self.components} of order {self.order}"
        return f"PCA {self.components} of order {self.order}"

    def frame_ratio(self, frame_model: dict) -> float:
        """The modelled frame time over unshadowed's (frame_cost.py)."""
        from .frame_cost import frame_ratio

        return frame_ratio(frame_model, self.kind, self.order, self.components)

    def cost(self, value_bytes: int = 2, frame_model: dict | None = None) -> tuple:
        """Sort key: bytes per texel, then the modelled frame cost (with a frame-cost model,
        frame_cost.py), then coefficients shaded, then raw, PCA, CPCA."""
        frame = round(self.frame_ratio(frame_model), 6) if frame_model is not None else 0.0
        return (self.bytes_per_texel(value_bytes), frame, self.values(),
                ("raw", "none", "pca", "cpca").index(self.kind), self.order, self.clusters)


CPCA_CLUSTERS = (4, 16)
CPCA_COMPONENTS = (4, 8)
CPCA_ORDERS = (4, 6, 8)  # the selection's time goes mostly to CPCA fits: not every order


def candidates(orders, pca: bool, raw: bool = True, none: bool = False, cpca: bool = False) -> list[Candidate]:
    """Raw order N for N in `orders`, PCA M (multiples of 4 below N², as layers hold four)
    of each of them, CPCA with CPCA_CLUSTERS clusters of CPCA_COMPONENTS components (orders
    CPCA_ORDERS), and none."""
    found = [Candidate("none", 0, 0)] if none else []
    for order in orders:
        if raw:
            found.append(Candidate("raw", order, order * order))
        if pca:
            found += [Candidate("pca", order, m) for m in range(4, order * order, 4)]
        if cpca and order in CPCA_ORDERS:
            found += [Candidate("cpca", order, m, k) for k in CPCA_CLUSTERS for m in CPCA_COMPONENTS
                      if m < order * order]
    return sorted(found, key=Candidate.cost)


def shading_matrices(lightings: list[np.ndarray]) -> list[np.ndarray]:
    """Per lighting ((LIGHTING_ORDER², 3) RGB SH, the sun unwindowed), the luminance
    product matrix M_L (64 x 64): G(n) = M_L h(n) is the projection of L(ω) max(n·ω, 0)."""
    return [sh_product_matrix(np.asarray(lighting, np.float64) @ LUMINANCE, REFERENCE_ORDER, REFERENCE_ORDER)
            for lighting in lightings]


def tilted_normals(normals: np.ndarray, degrees: float = NORMAL_TILT_DEGREES) -> np.ndarray:
    """(S, 5, 3): each normal and four normals tilted by `degrees` towards ±t and ±b of a
    frame about it."""
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    helper = np.where(np.abs(n[:, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    t = np.cross(helper, n)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    b = np.cross(n, t)
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    return np.stack([n, c * n + s * t, c * n - s * t, c * n + s * b, c * n - s * b], axis=1)


def shading_vectors(shading_normals: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """G(n) = M_L h(n) (..., 64) for normals (..., 3), h the clamped cosine to order 8."""
    unit = shading_normals.reshape(-1, 3).astype(np.float64)
    unit /= np.linalg.norm(unit, axis=1, keepdims=True)
    cosine = np.asarray(zonal_rotate(clamped_cosine_zonal(REFERENCE_ORDER), unit), np.float64)
    return (cosine @ matrix.T).reshape(*shading_normals.shape[:-1], -1)


def candidate_shading(candidate: Candidate, visibility: np.ndarray, shading: np.ndarray) -> np.ndarray:
    """S̃ (S, T) = 1/π Σ_i ṽ_i G_i of a candidate's visibility (S, 64) with G (S, T, 64);
    none is V = 1 (ṽ_0 = 2 sqrt(π), the rest 0)."""
    if candidate.kind == "none":
        return shading[..., 0] * (2.0 * math.sqrt(math.pi) / math.pi)
    count = candidate.order * candidate.order
    return np.einsum("si,sti->st", visibility[:, :count], shading[..., :count]) / math.pi


def relative_error(shaded: np.ndarray, truth: np.ndarray, noise: np.ndarray) -> float:
    """sqrt(max(Σ (S̃ - S)² - Σ σ², 0) / Σ S²)."""
    a, b = point_terms(shaded, truth, noise)
    return math.sqrt(ratio(a, b))


def point_terms(shaded: np.ndarray, truth: np.ndarray, noise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per sample point (rows; a point's normals together): a_j = Σ_t (d² - σ²) and
    b_j = Σ_t S², so that e² = Σ a / Σ b."""
    a = (((shaded - truth) ** 2) - noise ** 2).reshape(len(truth), -1).sum(axis=1)
    return a, (truth ** 2).reshape(len(truth), -1).sum(axis=1)


def ratio(a: np.ndarray, b: np.ndarray) -> float:
    """max(Σ a / Σ b, 0) (the debiasing can overshoot below zero)."""
    energy = float(b.sum())
    return max(float(a.sum()) / energy, 0.0) if energy > 0 else 0.0


def ratio_standard_error(a: np.ndarray, b: np.ndarray) -> float:
    """Standard error of Σ a / Σ b over points drawn at random: sqrt(Σ_j (a_j - r b_j)²) / Σ b
    to first order (the delta method)."""
    energy = float(b.sum())
    if not energy > 0:
        return 0.0
    r = float(a.sum()) / energy
    return math.sqrt(float(((a - r * b) ** 2).sum())) / energy


def reconstruct(candidate: Candidate, samples: np.ndarray, basis: dict, value_dtype) -> np.ndarray:
    """The candidate's visibility at the samples (S, 64), zero above its order, rounded as
    stored. `basis[order]` = (mean, basis rows) of the PCA of that order; `basis[(order,
    clusters)]` = such a pair per CPCA cluster (each sample takes the cluster that
    reconstructs it best, as CPCA assigns texels)."""
    out = np.zeros_like(samples)
    if candidate.kind == "none":
        return out  # shaded by the unshadowed formula, not from visibility
    count = candidate.order * candidate.order
    truncated = samples[:, :count]
    if candidate.kind == "raw":
        out[:, :count] = truncated.astype(value_dtype).astype(np.float64)
        return out
    pairs = [basis[candidate.order]] if candidate.kind == "pca" else basis[(candidate.order, candidate.clusters)]
    best = np.full(len(samples), np.inf)
    for mean, rows in pairs:
        weights = ((truncated - mean) @ rows[:candidate.components].T).astype(np.float16).astype(np.float64)
        rebuilt = mean + weights @ rows[:candidate.components]
        residual = ((rebuilt - truncated) ** 2).sum(axis=1)
        closer = residual < best
        out[closer, :count] = rebuilt[closer]
        best = np.minimum(best, residual)
    return out


def sample_pca(samples: np.ndarray, order: int, weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(mean, basis rows by decreasing variance) of the order-`order` truncation of the
    samples, each weighted by `weights` (default: equally): the basis a mesh of its own
    would get, or with texel shares the scene's. (A row's sign is left as eigh gives it: the
    reconstruction, (x - mean) . b b, does not depend on it.)"""
    truncated = samples[:, :order * order]
    if weights is None:
        mean = truncated.mean(axis=0)
        centred = truncated - mean
        covariance = centred.T @ centred / max(len(samples), 1)
    else:
        w = weights / weights.sum()
        mean = w @ truncated
        centred = truncated - mean
        covariance = (centred * w[:, None]).T @ centred
    eigenvalues, eigenvectors = np.linalg.eigh(covariance)
    return mean, eigenvectors[:, np.argsort(eigenvalues)[::-1]].T


def sample_cpca(samples: np.ndarray, order: int, clusters: int, iterations: int = 10) -> list[tuple]:
    """Per cluster, sample_pca of its samples: k-means (Lloyd) on the order-`order`
    truncation, started from the sample nearest the mean and then, one by one, the sample
    farthest from the centres so far (deterministic). One cluster is sample_pca itself."""
    if clusters == 1:
        return [sample_pca(samples, order)]
    truncated = samples[:, :order * order]
    centres = [truncated[np.argmin(((truncated - truncated.mean(axis=0)) ** 2).sum(axis=1))]]
    distance = ((truncated - centres[0]) ** 2).sum(axis=1)
    for _ in range(1, min(clusters, len(truncated))):
        centres.append(truncated[np.argmax(distance)])
        distance = np.minimum(distance, ((truncated - centres[-1]) ** 2).sum(axis=1))
    centres = np.array(centres)
    squares = (truncated ** 2).sum(axis=1, keepdims=True)

    def nearest(centres):  # |x - c|² = |x|² - 2 x.c + |c|²
        return np.argmin(squares - 2.0 * truncated @ centres.T + (centres ** 2).sum(axis=1), axis=1)

    for _ in range(iterations):
        member = nearest(centres)
        one_hot = member[None, :] == np.arange(len(centres))[:, None]
        counts = one_hot.sum(axis=1)
        sums = one_hot.astype(np.float64) @ truncated
        filled = counts > 0
        centres[filled] = sums[filled] / counts[filled, None]
    member = nearest(centres)
    return [sample_pca(samples[member == k], order) for k in range(len(centres)) if np.any(member == k)]


def evaluate(samples: np.ndarray, references: list[tuple], options: list[Candidate], value_dtype,
             basis: dict | None = None, frame_model: dict | None = None) -> list[dict]:
    """Every option's errors on one mesh's samples (S, 64), cheapest first: "total" (the
    worst over lightings of e), "error", its share beyond the most accurate option,
    sqrt(max(total² - best², 0)), and "standard_error" of that (over the points).
    `references`: per lighting (G (S, T, 64), truth (S, T), noise (S, T)). PCA bases are
    fitted on the samples unless `basis` is given."""
    if basis is None:
        basis = {order: sample_pca(samples, order) for order in {c.order for c in options if c.kind == "pca"}}
        basis |= {(c.order, c.clusters): sample_cpca(samples, c.order, c.clusters) for c in options if c.kind == "cpca"}
    value_bytes = np.dtype(value_dtype).itemsize
    found = []
    for c in sorted(options, key=lambda c: c.cost(value_bytes, frame_model)):
        visibility = reconstruct(c, samples, basis, value_dtype)
        terms = [point_terms(candidate_shading(c, visibility, shading), truth, noise)
                 for shading, truth, noise in references]
        squares = [ratio(a, b) for a, b in terms]
        worst = int(np.argmax(squares))
        found.append({"candidate": c, "label": c.label(), "bytes_per_texel": c.bytes_per_texel(value_bytes),
                      "frame_ratio": c.frame_ratio(frame_model) if frame_model is not None else None,
                      "total": math.sqrt(squares[worst]), "terms": terms, "worst_lighting": worst})
    best = min(found, key=lambda entry: entry["total"])
    for entry in found:
        entry["error"] = added_error(entry["total"], best["total"])
        # e_added² - e_best² over the same points and lighting: a paired difference, so the
        # points' shared floor does not count as uncertainty of the added part
        a, b = entry["terms"][entry["worst_lighting"]]
        floor_a, _ = best["terms"][entry["worst_lighting"]]
        entry["squared_spread"] = ratio_standard_error(a - floor_a, b)
        entry["standard_error"] = added_standard_error(entry["error"], entry["squared_spread"])
    for entry in found:
        del entry["terms"]
    return found


def added_error(total: float, floor: float) -> float:
    """sqrt(max(total² - floor², 0))."""
    return math.sqrt(max(total ** 2 - floor ** 2, 0.0))


def added_standard_error(added: float, squared_spread: float) -> float:
    """The standard error of e_added from that of e_added² (`squared_spread`): d e_added =
    d e_added² / (2 e_added), and sqrt(SE(e_added²)) where e_added is near 0."""
    return squared_spread / (2 * added) if added > math.sqrt(squared_spread) else math.sqrt(squared_spread)


def cheapest(evaluated: list[dict], budget: float) -> dict:
    """The first (cheapest) entry within `budget`; the most accurate when none is."""
    for entry in evaluated:
        if entry["error"] <= budget:
            return entry
    return min(evaluated, key=lambda entry: entry["error"])


def surface_samples(positions: np.ndarray, normals: np.ndarray, uv1: np.ndarray, page: np.ndarray,
                    indices: np.ndarray, triangles: np.ndarray, count: int, rng: np.random.Generator):
    """`count` points uniformly by area on `triangles`: (position, lightmap UV, page, unit
    normal)."""
    corners = positions[indices[triangles]]
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    if not area.sum() > 0:
        return None
    chosen = triangles[rng.choice(len(triangles), size=count, p=area / area.sum())]
    r1, r2 = rng.random(count), rng.random(count)
    root = np.sqrt(r1)
    weights = np.stack([1 - root, root * (1 - r2), root * r2], axis=1)  # uniform barycentrics
    corner_indices = indices[chosen]
    uv = np.einsum("sk,skc->sc", weights, uv1[corner_indices])
    point = np.einsum("sk,skc->sc", weights, positions[corner_indices])
    normal = np.einsum("sk,skc->sc", weights, normals[corner_indices])
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = np.where(length > 1e-12, normal / np.maximum(length, 1e-12), [[0.0, 1.0, 0.0]])
    return point, uv, page[corner_indices[:, 2]], normal  # the provoking (last) vertex's page, as the renderer


def bilinear(coefficients: np.ndarray, uv: np.ndarray, page: np.ndarray) -> np.ndarray:
    """Bilinear lightmap reads (P, H, W, C) at UVs in [0, 1] of their pages, texel centres
    at (i + 0.5) / W, clamped at the edges (the renderer's sampler). A PagedArray is read a
    page at a time, each page's samples from it (the same values as from the whole array)."""
    pages, height, width, count = coefficients.shape
    if not isinstance(coefficients, PagedArray):
        return _bilinear_reads(lambda yi, xi: coefficients[page, yi, xi], uv, width, height)
    values = np.empty((len(uv), count))
    for number in np.unique(page):
        mine = page == number
        texels = coefficients.page(int(number))
        values[mine] = _bilinear_reads(lambda yi, xi: texels[yi, xi], uv[mine], width, height)
    return values


def _bilinear_reads(read, uv: np.ndarray, width: int, height: int) -> np.ndarray:
    """bilinear's filter, `read(y, x)` giving the texels at in-range integer coordinates."""
    x = uv[:, 0] * width - 0.5
    y = uv[:, 1] * height - 0.5
    x0, y0 = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]

    def at(xi, yi):
        return read(np.clip(yi, 0, height - 1), np.clip(xi, 0, width - 1)).astype(np.float64)

    return ((1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0))
            + fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1)))


def valid_at(validity: np.ndarray, uv: np.ndarray, page: np.ndarray) -> np.ndarray:
    """Whether the texel under each UV was baked valid (P, H, W): samples on faces inside
    other geometry or flush against it (a wall's foot in the ground) are never seen, and
    their texels hold dilated neighbours, so the selection leaves them out."""
    pages, height, width = validity.shape
    x = np.clip(np.floor(uv[:, 0] * width).astype(np.int64), 0, width - 1)
    y = np.clip(np.floor(uv[:, 1] * height).astype(np.int64), 0, height - 1)
    return validity[page, y, x].astype(bool)


def orders_from(lowest: int = MIN_VISIBILITY_ORDER, highest: int = REFERENCE_ORDER) -> range:
    return range(max(lowest, MIN_VISIBILITY_ORDER), highest + 1)
