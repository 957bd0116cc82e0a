"""The technique catalogue as data: one entry per technique of the modeling guide.

Each entry says what the technique is, its parameters (units, typical values), where the numbers
come from, the tool(s) that build it and a ready example call, with English and Italian keywords
(the guide is Italian; its "ANALISI RICHIESTA" table maps request keywords to techniques). The
server serves every entry as a resource page (server/guidance.py) and ranks them against a
request in `suggest_technique` (server/tools/guidance.py).

Units are metres and degrees, as in every tool. Tool names are the server's; some are still being
built, so whether a tool exists is decided at run time from the server's registered tool list
(a tool that is not registered is reported "planned", never offered as callable). `fallback`
calls use only tools that exist today (build_vessel) to get a first version of the form.

Catalogue section names are the guide's own headings ("Sez. 7" etc. where it numbers them).
"""

from __future__ import annotations

import math
import re
import unicodedata
from dataclasses import dataclass, field
from typing import Any

# --- data types ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Param:
    """One parameter of a technique: its name in the tool, unit, typical value, meaning."""

    name: str
    unit: str
    typical: str
    meaning: str


@dataclass(frozen=True)
class Call:
    """A tool call: the tool's name and its arguments, JSON-ready."""

    tool: str
    args: dict[str, Any]
    note: str = ""


@dataclass(frozen=True)
class Keyword:
    """A request keyword (a word or a phrase) and how strongly it points at the technique."""

    text: str
    weight: float = 1.0


def kw(*texts: str, w: float = 1.0) -> tuple[Keyword, ...]:
    return tuple(Keyword(t, w) for t in texts)


@dataclass(frozen=True)
class Technique:
    slug: str
    title: str
    section: str
    summary: str
    keywords_en: tuple[Keyword, ...]
    keywords_it: tuple[Keyword, ...]
    tools: tuple[str, ...]
    example: tuple[Call, ...]
    parameters: tuple[Param, ...]
    sources: tuple[str, ...]
    notes: tuple[str, ...] = ()
    fallback: tuple[Call, ...] = ()
    family: str = "spine"  # which opening question leads here: spine/profiles/influences/graph

    @property
    def uri(self) -> str:
        return f"technique://{self.slug}"

    @property
    def keywords(self) -> tuple[Keyword, ...]:
        return self.keywords_en + self.keywords_it


# --- sources (full references, cited by key) -------------------------------------------------

WANG_2008 = (
    "Wang, Jüttler, Zheng, Liu, 'Computation of Rotation Minimizing Frames', ACM Transactions "
    "on Graphics 27(1), 2008 (double reflection, fourth order)"
)
RUNIONS_2007 = (
    "Runions, Lane, Prusinkiewicz, 'Modeling Trees with a Space Colonization Algorithm', "
    "Eurographics Workshop on Natural Phenomena, 2007"
)
MURRAY_1926 = (
    "Murray, 'The physiological principle of minimum work: I. The vascular system and the cost "
    "of blood volume', PNAS 12(3), 1926 (r_parent^3 = sum r_child^3)"
)
ASE_2015 = (
    "Lang et al., 'Recommendations for Cardiac Chamber Quantification by Echocardiography in "
    "Adults' (ASE/EACVI), J Am Soc Echocardiogr 28(1), 2015"
)
GRAY = "Gray's Anatomy: The Anatomical Basis of Clinical Practice (Standring, ed.), 41st ed., 2016"
PERLIN_1985 = "Perlin, 'An Image Synthesizer', SIGGRAPH 1985"
PERLIN_2002 = "Perlin, 'Improving Noise', SIGGRAPH 2002 (quintic fade, 12 gradients)"
WATSON_CRICK_1953 = (
    "Watson, Crick, 'Molecular Structure of Nucleic Acids', Nature 171, 1953 (B-DNA: 3.4 Å rise, "
    "10 base pairs per turn)"
)
KRUSKAL_1956 = (
    "Kruskal, 'On the shortest spanning subtree of a graph and the traveling salesman problem', "
    "Proc. AMS 7(1), 1956"
)
DELAUNAY_1934 = "Delaunay, 'Sur la sphère vide', Bull. Acad. Sci. URSS, 1934"
VORONOI_1908 = "Voronoi, 'Nouvelles applications des paramètres continus à la théorie des formes quadratiques', J. reine angew. Math. 134, 1908"
QHULL_1996 = "Barber, Dobkin, Huhdanpaa, 'The Quickhull algorithm for convex hulls', ACM TOMS 22(4), 1996 (scipy.spatial)"
LINDENMAYER_1968 = "Lindenmayer, 'Mathematical models for cellular interactions in development', J. Theor. Biol. 18, 1968 (L-systems)"
FACTS = "FACTS.md of this project (measured on bpy 5.x)"


def cat(section: str) -> str:
    return f"Catalogue (Blender Procedural skill), section '{section}'"


# --- example geometry (computed once, rounded so calls stay short) ------------------------------


def _r(v: float) -> float:
    return round(v, 4)


def helix_spine(
    samples: int, rise: float, twist_deg: float, radius: float, phase_deg: float = 0.0
) -> list[list[float]]:
    """Points of one helix strand (catalogue helix_spine): per sample, `rise` m up and
    `twist_deg` degrees around the z axis, at `radius` m from it."""
    tw, ph = math.radians(twist_deg), math.radians(phase_deg)
    return [
        [_r(radius * math.cos(i * tw + ph)), _r(radius * math.sin(i * tw + ph)), _r(i * rise)]
        for i in range(samples)
    ]


def lad_spine(n: int = 40) -> tuple[list[list[float]], list[float]]:
    """The catalogue's Left Anterior Descending coronary: an S curve with a 1 - 0.6 t taper (m)."""
    pts, radii = [], []
    for i in range(n):
        t = i / (n - 1)
        pts.append(
            [
                _r(0.02 * math.sin(t * math.pi)),
                _r(-0.01 * math.sin(t * 2 * math.pi)),
                _r(0.09 - t * 0.06),
            ]
        )
        radii.append(_r(0.003 * (1.0 - t * 0.6)))
    return pts, radii


def tropism_spine(steps: int = 40, step: float = 0.05, weight: float = 0.08) -> list[list[float]]:
    """A gravitropic branch by the catalogue's vector blending (Sez. 10):
    D = normalize((1 - W) L + W G) with G = (0, 0, -1), starting up and outwards."""
    pos = [0.0, 0.0, 0.0]
    d = [0.8, 0.0, 0.6]
    pts = [[0.0, 0.0, 0.0]]
    for _ in range(steps):
        b = [(1 - weight) * d[0], (1 - weight) * d[1], (1 - weight) * d[2] - weight]
        n = math.sqrt(sum(c * c for c in b))
        d = [c / n for c in b]
        pos = [p + step * c for p, c in zip(pos, d)]
        pts.append([_r(c) for c in pos])
    return pts


def oval_section(k: int = 24, ratio: float = 0.4) -> list[list[float]]:
    """The catalogue's oval handle section: (cos a, ratio sin a), scaled by the call's radius."""
    return [
        [_r(math.cos(a)), _r(ratio * math.sin(a))] for a in (2 * math.pi * j / k for j in range(k))
    ]


def handle_spine(n: int = 25) -> list[list[float]]:
    """A half-ring handle (m), as in the demo."""
    return [
        [_r(0.35 * math.cos(math.pi * t)), 0.0, _r(0.5 * math.sin(math.pi * t))]
        for t in (i / (n - 1) for i in range(n))
    ]


def s_spine(n: int = 24) -> list[list[float]]:
    """An S-shaped centre line 0.6 m long (m)."""
    return [
        [_r(0.25 * math.sin(2 * math.pi * t)), _r(0.6 * t), _r(0.12 * math.sin(math.pi * t))]
        for t in (i / (n - 1) for i in range(n))
    ]


def vertebra_calls(n: int = 5) -> tuple[Call, ...]:
    """The catalogue's lumbar_spine as capped cylinders: 33 mm spacing, lordosis 20 mm, body
    radius 22 mm, height 25 mm (tallest in the middle)."""
    calls = []
    for i in range(n):
        t = i / max(n - 1, 1)
        x = 0.02 * math.sin(t * math.pi)
        z = i * 0.033
        h = 0.025 * (1.0 - 0.1 * abs(t - 0.5))
        calls.append(
            Call(
                "build_vessel",
                {
                    "spine": [[_r(x), 0.0, _r(z - h / 2)], [_r(x), 0.0, _r(z + h / 2)]],
                    "radius": 0.022,
                    "segments": 32,
                    "name": f"L{i + 1}_Vertebra",
                },
            )
        )
    return tuple(calls)


LAD, LAD_RADII = lad_spine()
DNA_SAMPLES_PER_BP = 4  # the strand is sampled 4x per base pair so the sweep stays round
DNA_STRAND_1 = helix_spine(20 * DNA_SAMPLES_PER_BP, 0.34 / 4, 36 / 4, 1.0)
DNA_STRAND_2 = helix_spine(20 * DNA_SAMPLES_PER_BP, 0.34 / 4, 36 / 4, 1.0, phase_deg=180)
RMF_HELIX = helix_spine(96, 0.03, 360 / 32, 1.0)  # three turns, 32 samples per turn

HEART_FRAMES_M = [
    # The catalogue's HEART_FRAMES (z_norm, rx, ry, offset_x, bump_start, bump_end, bump_k),
    # converted from cm to m (recipes/heart.py keeps the same conversion).
    [0.00, 0.006, 0.006, 0.0, 0, 0, 0.0],
    [0.54, 0.043, 0.031, -0.002, 180, 340, 0.0043],
    [1.00, 0.010, 0.008, 0.0, 0, 0, 0.0],
]
# --- the catalogue -----------------------------------------------------------------------------

TECHNIQUES: tuple[Technique, ...] = (
    Technique(
        slug="rotation-minimizing-frames",
        title="Rotation-minimizing frames (parallel transport)",
        section="IL PRINCIPIO FONDAMENTALE — Frame Propagation",
        summary=(
            "Every point of a curve carries a frame (tangent T, normal N, binormal B). Frenet "
            "frames flip on straight runs and drift on complex curves; parallel transport turns "
            "the frame only as much as the tangent turns (M_{n+1} = M_n · T · R), so sections "
            "swept along the curve never flip or twist. build_vessel uses the double-reflection "
            "method (fourth order), with spline or chord tangents."
        ),
        keywords_en=(
            *kw("rotation minimizing frame", "parallel transport", "frenet", w=2.0),
            *kw("frame flip", "flipping", "no twist", "twisting", "torsion", "drift"),
            *kw("frame", w=0.5),
        ),
        keywords_it=(
            *kw("trasporto parallelo", "propagazione del frame", w=2.0),
            *kw("torsione", "deriva", "ribaltamento"),
        ),
        tools=("build_vessel",),
        example=(
            Call(
                "build_vessel",
                {"spine": RMF_HELIX, "radius": 0.08, "segments": 16, "name": "RMF_Helix"},
                "A three-turn helix: the section stays untwisted (double-reflection RMF).",
            ),
        ),
        parameters=(
            Param("spine", "m", "≥ 32 samples per turn of a helix", "centre-line points, in order"),
            Param(
                "tangent_mode",
                "-",
                "'spline' (smooth curves), 'chord' (polylines with corners)",
                "how tangents are estimated from the points; it dominates the frame error",
            ),
        ),
        sources=(
            WANG_2008,
            cat("IL PRINCIPIO FONDAMENTALE — Frame Propagation"),
            FACTS + ": at 32 samples/turn the rotation method errs 10°, double reflection 1.6e-4°",
        ),
        notes=(
            "Quality rule 1 of the catalogue: always parallel transport on tubes and chains, "
            "never Frenet-Serret.",
            "Re-orthonormalization every 10-20 steps (catalogue reortho) is not needed here: the "
            "double-reflection frames are orthonormal to round-off.",
        ),
    ),
    Technique(
        slug="profile-loft",
        title="Loft from profiles (build_shell)",
        section="LOFT DA PROFILI — build_shell",
        summary=(
            "Rings of vertices (ellipses with an optional bump) placed along an axis and joined by "
            "quads: bodies whose cross-section changes along their length — hearts, vases, "
            "bottles, vertebral bodies."
        ),
        keywords_en=(
            *kw("loft", "variable profile", "variable profiles", w=2.0),
            *kw("profile", "cross section", "bottle", "shell", "rings"),
            *kw("vase", w=0.5),  # Italian 'vaso' (same stem) is a blood vessel in the table
        ),
        keywords_it=(
            *kw("profili variabili", "loft", w=2.0),
            *kw("profilo", "sezioni trasversali", "bottiglia", "guscio", "anelli"),
        ),
        tools=("build_shell",),
        example=(
            Call(
                "build_shell",
                {
                    "profiles": HEART_FRAMES_M,
                    "total_height": 0.13,
                    "unit": 1.0,
                    "segments": 32,
                    "rings_between": 4,
                    "name": "Shell",
                },
                "Rows (z_norm, rx, ry, offset_x, bump_start_deg, bump_end_deg, bump_k) in metres "
                "(unit=1); rings_between adds smooth (PCHIP) rings between table rows.",
            ),
        ),
        parameters=(
            Param("profiles[].z_norm", "-", "0 (apex) .. 1 (base)", "ring height as a fraction"),
            Param("profiles[].rx, ry", "m", "heart: 0.043 x 0.031 at z_norm 0.54", "semi-axes"),
            Param("profiles[].offset_x", "m", "-0.002", "lateral shift of the ring centre"),
            Param(
                "profiles[].bump_start/end/k",
                "deg, deg, m",
                "180, 340, 0.0043 (right ventricle)",
                "angular range and height of a radial bump",
            ),
            Param("total_height", "m", "0.13 (adult heart)", "height of the whole shell"),
            Param("segments", "-", "32", "points per ring"),
        ),
        sources=(cat("LOFT DA PROFILI — build_shell"), ASE_2015, GRAY),
        notes=(
            "The catalogue's table is in cm with UNIT = 0.1; here everything is metres.",
            "Three rings make a double cone; add intermediate rows for a rounded outline.",
        ),
        family="profiles",
    ),
    Technique(
        slug="anatomical-heart",
        title="Heart and great vessels (shell + cavities + vessels)",
        section="LOFT DA PROFILI / BOOLEAN PER CAVITÀ INTERNE / PATTERN RICORRENTI",
        summary=(
            "The catalogue's heart (Approach C): an outer shell lofted from anatomical profiles, "
            "subdivided, four ellipsoidal chambers carved by boolean difference, the cavity faces "
            "given an endocardium material, and coronary vessels swept along S curves."
        ),
        keywords_en=(
            *kw("heart", "cardiac", "ventricle", "atrium", "myocardium", w=2.0),
            *kw("heart chamber", "heart chambers", w=2.0),
            *kw("vessel", "artery", "vein", "aorta", "blood vessel"),
            *kw("chamber", w=0.5),
        ),
        keywords_it=(
            *kw("cuore", "cardiaco", "ventricolo", "atrio", "miocardio", w=2.0),
            *kw("camere cardiache", w=2.0),
            *kw("vaso", "arteria", "vena", "aorta", "vaso sanguigno"),
            *kw("camera", w=0.5),
        ),
        tools=(
            "build_heart",
            "build_shell",
            "subdivide",
            "add_cavity",
            "assign_cavity_material",
            "build_vessel",
            "cutaway_preview",
        ),
        example=(
            Call(
                "build_heart",
                {"height": 0.13, "name": "Heart"},
                "One call: loft, subdivide, four chambers (ASE-range defaults), materials.",
            ),
            Call(
                "build_vessel",
                {"spine": LAD, "radii": LAD_RADII, "segments": 10, "name": "Coronary_LAD"},
                "The catalogue's LAD coronary: S curve, 3 mm radius tapering to 1.2 mm.",
            ),
            Call(
                "cutaway_preview",
                {"axis": "y", "size": 256},
                "Look inside: the chambers, cut open.",
            ),
        ),
        fallback=(
            Call(
                "build_vessel",
                {"spine": LAD, "radii": LAD_RADII, "segments": 10, "name": "Coronary_LAD"},
                "The catalogue's LAD coronary: S curve, 3 mm radius tapering to 1.2 mm.",
            ),
        ),
        parameters=(
            Param("height", "m", "0.13 (Gray's: ~12 cm)", "apex to base of an adult heart"),
            Param(
                "lv_center / lv_semi_axes",
                "m",
                "(0.011, -0.001, 0.048) / 0.020 x 0.016 x 0.031",
                "left ventricle (catalogue: 0.025 x 0.020 x 0.045 at (0.02, 0, 0.04))",
            ),
            Param(
                "rv_center / rv_semi_axes",
                "m",
                "(-0.022, 0.008, 0.050) / 0.009 x 0.011 x 0.028",
                "right ventricle (catalogue: 0.016 x 0.012 x 0.038)",
            ),
            Param(
                "la_center / la_semi_axes",
                "m",
                "(0.013, -0.008, 0.097) / 0.014 x 0.012 x 0.014",
                "left atrium (catalogue: 0.017 x 0.013 x 0.016)",
            ),
            Param(
                "ra_center / ra_semi_axes",
                "m",
                "(-0.017, -0.006, 0.097) / 0.013 x 0.013 x 0.016",
                "right atrium (catalogue: 0.018 x 0.015 x 0.021)",
            ),
            Param("subdivision_levels", "-", "2 (before the booleans)", "Catmull-Clark levels"),
            Param("LAD radius", "m", "0.003 tapering by 1 - 0.6 t", "coronary artery"),
        ),
        sources=(ASE_2015, GRAY, cat("BOOLEAN PER CAVITÀ INTERNE"), cat("PATTERN RICORRENTI")),
        notes=(
            "Order (quality rule 2): base mesh -> subdivide (apply) -> boolean -> materials.",
            "Check the statistics after each boolean: volume must drop by about the cutter's "
            "volume and the mesh must stay watertight (the MANIFOLD solver silently does nothing "
            "on non-manifold input).",
            "The catalogue mixes cm (shell table) and m (cavities); here all is metres. Its "
            "chambers break through a three-ring shell, so build_heart uses a rounded profile "
            "and chambers within the ASE/EACVI ranges (recipes/heart.py).",
            "Step by step instead of build_heart: build_shell (the profile table) -> subdivide "
            "-> add_cavity per chamber -> assign_cavity_material; see technique://profile-loft "
            "and technique://boolean-cavity.",
        ),
        family="profiles",
    ),
    Technique(
        slug="double-helix",
        title="Parametric helices (DNA, collagen)",
        section="ELICHE PARAMETRICHE — DNA e strutture ripetitive",
        summary=(
            "Strands that advance a fixed rise and turn a fixed twist per step around an axis, "
            "swept as tubes; the DNA double helix has two strands half a turn apart joined by "
            "base-pair bars, collagen three strands."
        ),
        keywords_en=(
            *kw("dna", "double helix", "triple helix", "helix", "collagen", w=2.0),
            *kw("helical", "spiral", "strand", "strands", "base pair", "coil", "spring"),
        ),
        keywords_it=(
            *kw("elica", "doppia elica", "tripla elica", "collagene", w=2.0),
            *kw("elicoidale", "spirale", "filamento", "filamenti", "coppia di basi", "molla"),
        ),
        tools=("build_helix",),
        example=(
            Call(
                "build_helix",
                {
                    "strands": 2,
                    "steps": 20,
                    "rise": 0.34,
                    "twist_deg": 36.0,
                    "radius": 1.0,
                    "strand_radius": 0.08,
                    "rungs": True,
                    "name": "DNA",
                },
                "B-DNA scaled 1 nm -> 1 m: 0.34 rise and 36° per base pair, radius 1.",
            ),
        ),
        fallback=(
            Call(
                "build_vessel",
                {"spine": DNA_STRAND_1, "radius": 0.08, "segments": 8, "name": "Strand_1"},
            ),
            Call(
                "build_vessel",
                {"spine": DNA_STRAND_2, "radius": 0.08, "segments": 8, "name": "Strand_2"},
                "Second strand: phase 180°. Base-pair bars need build_helix.",
            ),
        ),
        parameters=(
            Param(
                "rise", "m per step", "B-DNA 0.34 (nm scaled x1e9); collagen 0.286", "axial advance"
            ),
            Param(
                "twist",
                "deg per step",
                "B-DNA 36 (10 bp per turn); collagen 108",
                "rotation per step",
            ),
            Param("radius", "m", "B-DNA 1.0; collagen 0.46", "strand distance from the axis"),
            Param("strands", "-", "2 (DNA), 3 (collagen)", "strands, evenly phased"),
            Param("strand_radius", "m", "0.08", "backbone tube radius"),
        ),
        sources=(
            cat("ELICHE PARAMETRICHE — DNA e strutture ripetitive"),
            WATSON_CRICK_1953,
            WANG_2008,
        ),
        notes=(
            "Sample each strand several times per base pair (4 here) so the swept tube is round.",
            "Catalogue fix: bmesh.ops.create_cylinder does not exist in Blender 4+/5+.",
        ),
    ),
    Technique(
        slug="vertebral-column",
        title="Vertebral column (chain of vertebral bodies)",
        section="PATTERN RICORRENTI — Colonna vertebrale",
        summary=(
            "Vertebral bodies placed along a curved spine (lumbar lordosis, thoracic kyphosis), "
            "each derived from the previous one (matrix propagation with per-segment angles), "
            "optionally joined by discs."
        ),
        keywords_en=(
            *kw("spinal column", "vertebral column", "vertebra", "vertebrae", w=2.0),
            *kw("backbone", "lumbar", "lordosis", "kyphosis", "intervertebral disc"),
            *kw("spine", w=0.5),
        ),
        keywords_it=(
            *kw("colonna vertebrale", "vertebra", "vertebre", w=2.0),
            *kw(
                "colonna", "lombare", "lordosi", "cifosi", "spina dorsale", "disco intervertebrale"
            ),
        ),
        tools=("build_vertebral_column",),
        example=(
            Call(
                "build_vertebral_column",
                {
                    "count": 5,
                    "spacing": 0.033,
                    "radius": 0.022,
                    "heights": 0.025,
                    "angles_deg": 8.0,
                    "name": "Lumbar",
                },
                "angles_deg: the turn between neighbours (lordosis), propagated (Sez. 7).",
            ),
        ),
        fallback=vertebra_calls(),
        parameters=(
            Param("count", "-", "5 lumbar (L1-L5)", "vertebrae"),
            Param("spacing", "m", "0.033", "centre to centre"),
            Param("radius", "m", "0.022", "vertebral body radius"),
            Param("heights", "m", "0.025, tallest mid-column", "vertebral body height(s)"),
            Param(
                "angles_deg",
                "deg per joint",
                "a few degrees (lordosis ~20 mm bulge over L1-L5)",
                "turn between neighbouring vertebrae",
            ),
        ),
        sources=(
            GRAY,
            cat("PATTERN RICORRENTI"),
            cat("CRESCITA COME PROPAGAZIONE MATRICIALE (Sez. 7)"),
        ),
        notes=(
            "'spine' in this catalogue usually means a centre line; the vertebral column is "
            "'colonna vertebrale'.",
        ),
    ),
    Technique(
        slug="generalized-cylinder",
        title="Generalized cylinder: a tube along a 3D curve",
        section="GENERALIZED CYLINDER — tubo lungo una curva",
        summary=(
            "A circular section swept along a centre line with rotation-minimizing frames: "
            "vessels, cables, pipes, tentacles; taper with per-point radii, close loops, cap ends."
        ),
        keywords_en=(
            *kw("tube", "cable", "generalized cylinder", "tube along a curve", w=2.0),
            *kw("pipe", w=1.5),
            *kw("wire", "hose", "rope", "tentacle", "sweep", "torus knot", "taper", "vessel"),
        ),
        keywords_it=(
            *kw("tubo", "cavo", "cilindro generalizzato", "tubo su curva", w=2.0),
            *kw("filo", "corda", "tentacolo", "vaso", "rastremato"),
        ),
        tools=("build_vessel",),
        example=(
            Call(
                "build_vessel",
                {
                    "spine": s_spine(),
                    "radii": [_r(0.05 * (1.0 - 0.6 * i / 23)) for i in range(24)],
                    "segments": 24,
                    "name": "Tube",
                },
                "An S-shaped tapered tube; closed=true (caps=false) for loops.",
            ),
        ),
        parameters=(
            Param("radius", "m", "0.003 coronary .. 0.1", "tube radius"),
            Param("radii", "m", "one per spine point", "taper (overrides radius)"),
            Param("segments", "-", "8 (thin) .. 32; 3..512", "points around the section"),
            Param("closed", "-", "false", "the spine is a loop"),
            Param("caps", "-", "true unless closed", "close the ends (watertight)"),
        ),
        sources=(cat("GENERALIZED CYLINDER — tubo lungo una curva"), WANG_2008),
    ),
    Technique(
        slug="custom-section-sweep",
        title="Sweep of a custom section (oval handle, flat ribbon, rectangle)",
        section="GENERALIZED CYLINDER — build_vessel_custom_section",
        summary=(
            "Like the generalized cylinder, with any simple closed polygon as the section in the "
            "frame's normal/binormal plane: oval handles, intestine, bronchi, rectangular ducts."
        ),
        keywords_en=(
            *kw("custom section", "oval", "handle", "elliptical section", w=2.0),
            *kw("rectangular section", "flat section", "ribbon", "profile shape", "bronchi"),
            *kw("intestine", w=0.5),
        ),
        keywords_it=(
            *kw("sezione personalizzata", "manico", "ovale", "manico ovale", w=2.0),
            *kw("sezione ellittica", "sezione rettangolare", "nastro", "bronchi"),
            *kw("intestino", w=0.5),
        ),
        tools=("build_vessel",),
        example=(
            Call(
                "build_vessel",
                {
                    "spine": handle_spine(),
                    "section": oval_section(),
                    "radius": 0.06,
                    "name": "OvalHandle",
                },
                "The section is scaled by radius: use radius=1 for a section in absolute metres.",
            ),
        ),
        parameters=(
            Param(
                "section", "m (x radius)", "oval (cos a, 0.4 sin a), 24 points", "closed polygon"
            ),
            Param("radius", "m", "0.06", "scale of the section"),
        ),
        sources=(cat("GENERALIZED CYLINDER — build_vessel_custom_section"), WANG_2008),
        notes=("The section must be simple (no self-crossing); it is checked.",),
    ),
    Technique(
        slug="differential-growth",
        title="Differential growth (corrugated organic surfaces)",
        section="CRESCITA DIFFERENZIALE — superfici organiche",
        summary=(
            "A surface whose edges grow toward a rest length while nearby vertices repel: it "
            "buckles into ruffles and folds — leaf edges, bark, intestine, brain cortex, coral."
        ),
        keywords_en=(
            *kw("differential growth", "corrugated", "ruffled", "wrinkled", w=2.0),
            *kw("growth", "organic", "folds", "coral", "brain", "cortex", "lettuce", "leaf edge"),
            *kw("intestine", w=0.5),
        ),
        keywords_it=(
            *kw("crescita differenziale", "corrugato", "increspato", w=2.0),
            *kw("crescita", "organico", "pieghe", "corallo", "cervello", "corteccia", "ondulato"),
            *kw("intestino", w=0.5),
        ),
        tools=("differential_growth", "subdivide"),
        example=(
            Call(
                "differential_growth",
                {
                    "preset": "disc",
                    "preset_radius": 0.1,
                    "iterations": 60,
                    "growth_rate": 0.02,
                    "seed": 1,
                    "name": "Ruffle",
                },
                "A jittered disc that ruffles; give target=<mesh> to grow your own surface.",
            ),
        ),
        parameters=(
            Param("growth_rate", "1/iteration", "0.01 .. 0.05", "rest-length growth per step"),
            Param("iterations", "-", "50 .. 200", "growth steps"),
            Param(
                "boundary_stiffness", "0..1", "0 free .. 1 pinned", "how much the border resists"
            ),
            Param("rest_length", "m", "mean edge length", "ideal edge length at the start"),
            Param("target / preset", "-", "a subdivided mesh, or 'disc' / 'circle'", "what grows"),
        ),
        sources=(cat("CRESCITA DIFFERENZIALE — superfici organiche"), FACTS),
        notes=(
            "A perfectly regular grid has zero growth force (every edge at the mean length): "
            "jitter the start mesh.",
            "Subdivide (apply) before growing a mesh of your own, or growth acts on the coarse "
            "base mesh: subdivide(target=..., levels=2) first.",
        ),
        family="influences",
    ),
    Technique(
        slug="boolean-cavity",
        title="Internal cavities by boolean difference",
        section="BOOLEAN PER CAVITÀ INTERNE",
        summary=(
            "Ellipsoidal cutters subtracted from a closed shell (boolean DIFFERENCE) leave "
            "internal chambers; the faces that line a cavity get their own material "
            "(endocardium vs myocardium)."
        ),
        keywords_en=(
            *kw("cavity", "cavities", "internal void", w=2.0),
            *kw("chamber", "hollow", w=1.5),
            *kw("void", "boolean", "carve", "cut out", "inner material", "endocardium"),
        ),
        keywords_it=(
            *kw("cavita", "vuoto interno", w=2.0),
            *kw("camera", "camere", "cavo interno", w=1.5),
            *kw("booleana", "scavare", "endocardio"),
        ),
        tools=(
            "add_ellipsoid",
            "subdivide",
            "add_cavity",
            "assign_cavity_material",
            "cutaway_preview",
        ),
        example=(
            Call(
                "add_ellipsoid",
                {"center": [0.0, 0.0, 0.065], "semi_axes": [0.045, 0.035, 0.065], "name": "Shell"},
                "A closed shell to carve (any watertight mesh will do).",
            ),
            Call("subdivide", {"target": "Shell", "levels": 1}, "Subdivide BEFORE the boolean."),
            Call(
                "add_cavity",
                {"target": "Shell", "center": [0.0, 0.0, 0.06], "semi_axes": [0.025, 0.02, 0.04]},
                "An LV-sized ellipsoidal chamber; the verdict says whether it is enclosed.",
            ),
            Call(
                "assign_cavity_material",
                {"target": "Shell", "material": "endocardium", "base_material": "myocardium"},
            ),
            Call("cutaway_preview", {"axis": "y", "size": 256}, "Look inside."),
        ),
        parameters=(
            Param("center", "m", "inside the shell", "cavity centre (world space)"),
            Param("semi_axes", "m", "LV 0.025 x 0.020 x 0.045", "ellipsoid semi-axes"),
            Param("solver", "-", "EXACT (robust), FLOAT, MANIFOLD", "Blender boolean solver"),
        ),
        sources=(cat("BOOLEAN PER CAVITÀ INTERNE"), ASE_2015, FACTS),
        notes=(
            "Quality rule 2: subdivide before the boolean, never after.",
            "Quality rule 7: verify the mesh after a boolean (watertight, volume decreased).",
            "Blender 5 solvers: EXACT, FLOAT, MANIFOLD (FAST is gone).",
        ),
        family="profiles",
    ),
    Technique(
        slug="matrix-propagation",
        title="Growth as matrix propagation (Sez. 7)",
        section="CRESCITA COME PROPAGAZIONE MATRICIALE (Sez. 7)",
        summary=(
            "Each element of a chain is derived from the previous one in its local frame: "
            "M_{n+1} = M_n · T(d) · R(α, β). Constant angles give helices and spirals; angles "
            "from tables, noise or rewriting rules (L-systems) give vertebral columns, trees, "
            "bronchi."
        ),
        keywords_en=(
            *kw("matrix propagation", "l-system", "lsystem", w=2.0),
            *kw("recursive", "fractal", "logarithmic spiral", "nautilus", "chain", "turtle"),
            *kw("vertebra", w=0.5),
        ),
        keywords_it=(
            *kw("propagazione matriciale", "l-system", w=2.0),
            *kw("ricorsivo", "frattale", "spirale logaritmica", "catena"),
            *kw("vertebra", w=0.5),
        ),
        tools=("grow_path",),
        example=(
            Call(
                "grow_path",
                {
                    "steps": 120,
                    "step_length": 0.01,
                    "alpha_deg": 3.0,
                    "beta_deg": 1.0,
                    "sweep_radius": 0.004,
                    "name": "Chain",
                },
                "alpha_deg/beta_deg: degrees per step about local X/Y; constant angles give a helix.",
            ),
        ),
        parameters=(
            Param("step", "m", "0.005 .. 0.05", "advance along local Z per step"),
            Param("alpha, beta", "deg per step", "0 .. 10", "local rotations about X and Y"),
            Param("steps", "-", "50 .. 2000", "chain length"),
        ),
        sources=(
            cat("CRESCITA COME PROPAGAZIONE MATRICIALE (Sez. 7)"),
            LINDENMAYER_1968,
            WANG_2008,
        ),
        notes=("The first frame (the seed) determines the whole form.",),
        family="influences",
    ),
    Technique(
        slug="tropism",
        title="Tropism: growth bent by global influences (Sez. 10.A)",
        section="CRESCITA ORGANICA: DAL LOCALE AL GLOBALE (Sez. 10) — A. Tropismo",
        summary=(
            "Vector blending D = normalize((1 - W) L + W G): the local direction L is mixed with a "
            "global influence G — gravity (0, 0, -1), a light point, a wall to climb, an obstacle "
            "to avoid — so branches droop, turn to the light or wrap around rocks."
        ),
        keywords_en=(
            *kw("tropism", "gravitropism", "phototropism", "thigmotropism", "vine", w=2.0),
            *kw("creeper", "weeping willow", "toward the light", "roots", "climbing plant"),
            *kw("gravity", "attractor", "obstacle", "avoid", "droop"),
        ),
        keywords_it=(
            *kw("tropismo", "gravitropismo", "fototropismo", "tigmotropismo", "vite", w=2.0),
            *kw("rampicante", "salice piangente", "verso la luce", "radici", "pianta rampicante"),
            *kw("gravita", "attrattore", "ostacolo", "evitare"),
        ),
        tools=("grow_path",),
        example=(
            Call(
                "grow_path",
                {
                    "mode": "tropism",
                    "steps": 80,
                    "step_length": 0.02,
                    "direction": [0.8, 0.0, 0.6],
                    "W": 0.08,
                    "influences": [{"type": "gravity"}],
                    "sweep_radius": 0.01,
                    "name": "Branch",
                },
            ),
        ),
        fallback=(
            Call(
                "build_vessel",
                {"spine": tropism_spine(), "radius": 0.01, "segments": 12, "name": "Branch"},
                "Centre line precomputed by vector blending with gravity, W = 0.08.",
            ),
        ),
        parameters=(
            Param("W (weight)", "0..1", "0.05 .. 0.4", "share of the global influence per step"),
            Param("G gravity", "unit vector", "(0, 0, -1)", "weeping willow, knotted roots"),
            Param("G light", "point, m", "norm(P_light - P_n)", "branches toward a window"),
            Param("G repulsion", "point, m", "norm(P_n - P_obstacle)", "roots around a stone"),
        ),
        sources=(cat("CRESCITA ORGANICA: DAL LOCALE AL GLOBALE (Sez. 10)"), WANG_2008),
        family="influences",
    ),
    Technique(
        slug="noise-field",
        title="Perlin noise vector field (sinuous paths, Sez. 10.B)",
        section="CRESCITA ORGANICA: DAL LOCALE AL GLOBALE (Sez. 10) — B. Perlin Noise Vector Field",
        summary=(
            "The global influence is a smooth 3D noise field sampled at the growing tip: paths "
            "meander without the zig-zag of per-step random angles — sinuous coronaries, "
            "knotted roots, worms."
        ),
        keywords_en=(
            *kw("noise", "perlin", "sinuous", "organic noise", "sinuous coronary", w=2.0),
            *kw("wavy", "meandering", "wiggly", "curly", "worm", "knotted roots"),
        ),
        keywords_it=(
            *kw(
                "rumore", "rumore organico", "sinuoso", "coronaria sinuosa", "corona sinuosa", w=2.0
            ),
            *kw("serpeggiante", "tortuoso", "verme", "radici nodose"),
        ),
        tools=("grow_path",),
        example=(
            Call(
                "grow_path",
                {
                    "mode": "tropism",
                    "steps": 150,
                    "step_length": 0.002,
                    "W": 0.25,
                    "influences": [{"type": "noise", "frequency": 3.0, "seed": 42}],
                    "sweep_radius": 0.0015,
                    "name": "Coronary",
                },
            ),
        ),
        fallback=(
            Call(
                "build_vessel",
                {"spine": LAD, "radii": LAD_RADII, "segments": 10, "name": "Coronary_LAD"},
                "A smooth S curve standing in for a noise-driven path.",
            ),
        ),
        parameters=(
            Param("scale", "1/m", "3.0", "noise frequency (lattice cells per metre)"),
            Param("weight W", "0..1", "0.2 .. 0.4 for coronaries", "share of the noise direction"),
            Param("seed", "-", "any integer", "which noise field"),
        ),
        sources=(
            cat("CRESCITA ORGANICA: DAL LOCALE AL GLOBALE (Sez. 10)"),
            PERLIN_1985,
            PERLIN_2002,
        ),
        family="influences",
    ),
    Technique(
        slug="space-colonization",
        title="Space colonization (dendritic trees, Sez. 10.C)",
        section="CRESCITA ORGANICA: DAL LOCALE AL GLOBALE (Sez. 10) — C. Space Colonization",
        summary=(
            "Attraction points fill a volume; tree nodes grow toward the attractors within their "
            "influence radius and remove those within the kill distance: branching structures "
            "that fill exactly the given space — vascular trees, crowns, lightning, sponges."
        ),
        keywords_en=(
            *kw("space colonization", "space colonisation", "vascular tree", "dendritic", w=2.0),
            *kw("vascular network", "capillaries", "branching", "tree", "crown", "attractors"),
        ),
        keywords_it=(
            *kw("colonizzazione dello spazio", "space colonization", "albero vascolare", w=2.0),
            *kw(
                "dendritico",
                "rete vascolare",
                "capillari",
                "ramificazione",
                "albero",
                "chioma",
                "attrattori",
            ),
        ),
        tools=("scatter_points", "space_colonization", "sweep_graph"),
        example=(
            Call(
                "scatter_points",
                {
                    "mode": "sphere",
                    "center": [0.0, 0.0, 0.065],
                    "radii": [0.045, 0.035, 0.06],
                    "count": 500,
                    "seed": 1,
                    "name": "Attractors",
                },
                "500 attractors in a heart-sized volume.",
            ),
            Call(
                "space_colonization",
                {
                    "attractors_object": "Attractors",
                    "roots": [
                        {"position": [0.01, 0.0, 0.13], "direction": [0.0, 0.0, -1.0]},
                        {"position": [-0.01, 0.0, 0.13], "direction": [0.0, 0.0, -1.0]},
                        {"position": [0.0, 0.01, 0.13], "direction": [0.0, 0.0, -1.0]},
                    ],
                    "step": 0.002,
                    "influence_radius": 0.02,
                    "kill_distance": 0.004,
                    "name": "VascularTree",
                },
                "Three sprouts (LAD, RCA, LCX); the result is a graph (edges).",
            ),
            Call(
                "sweep_graph",
                {"graph_object": "VascularTree", "root_radius": 0.0015, "join": False},
                "Tubes with Murray radii (join=true unions them into one closed mesh).",
            ),
        ),
        parameters=(
            Param("attractors", "-", "500", "points filling the volume"),
            Param("step D", "m", "0.002 (coronaries)", "growth per iteration"),
            Param("influence_radius d_i", "m", "about 5-10 D (rule of thumb)", "attractor reach"),
            Param(
                "kill_distance d_k",
                "m",
                "about 2 D (rule of thumb), < d_i",
                "removes reached attractors",
            ),
        ),
        sources=(RUNIONS_2007, cat("CRESCITA ORGANICA: DAL LOCALE AL GLOBALE (Sez. 10)"), FACTS),
        notes=(
            "The catalogue's pseudocode never branches and plain growth oscillates; the recipe "
            "has a stop rule (a child that lands on an existing node is skipped).",
            "The result is a graph: give it thickness with sweep_graph (Murray radii).",
        ),
        family="influences",
    ),
    Technique(
        slug="state-machine-growth",
        title="State machine growth with fillets (Sez. 11)",
        section="STATE MACHINE GROWTH (Sezione 11)",
        summary=(
            "Straight growth until an accumulated distance reaches a waypoint, then a turn to the "
            "next direction (rotation_difference), immediate (a sharp elbow: pipework) or spread "
            "over N steps (a fillet: bamboo, aorta, vertebra to vertebra)."
        ),
        keywords_en=(
            *kw(
                "state machine",
                "bamboo",
                "pipework",
                "piping",
                "plumbing",
                "waypoint",
                "waypoints",
                w=2.0,
            ),
            *kw("duct", "industrial pipe", w=1.5),
            *kw("conduit", "elbow", "fillet", "right angle", "ventilation duct"),
        ),
        keywords_it=(
            *kw("macchina a stati", "bambu", "tubatura", "tubature", "waypoint", w=2.0),
            *kw("condotto", "raccordo", w=1.5),
            *kw("gomito", "condotto di aerazione", "angolo retto"),
        ),
        tools=("grow_path",),
        example=(
            Call(
                "grow_path",
                {
                    "mode": "waypoints",
                    "waypoints": [[5.0, [1, 0, 0]], [8.0, [0, 0, 1]], [12.0, [0, 1, 0]]],
                    "step_length": 0.1,
                    "fillet_steps": 1,
                    "sweep_radius": 0.2,
                    "name": "Pipe",
                },
                "(distance m, direction) pairs; fillet_steps 1 = sharp elbows, 3-5 = bamboo.",
            ),
        ),
        fallback=(
            Call(
                "build_vessel",
                {
                    "spine": [[0, 0, 0], [5, 0, 0], [5, 0, 8], [5, 12, 8]],
                    "radius": 0.2,
                    "tangent_mode": "chord",
                    "name": "Pipe",
                },
                "The waypoint polyline with sharp corners (fillet_steps = 1).",
            ),
        ),
        parameters=(
            Param(
                "waypoints",
                "(m, unit vector)",
                "[(5, +X), (8, +Z), (12, +Y)]",
                "segment length, new direction",
            ),
            Param(
                "fillet_steps",
                "-",
                "1 pipework, 3-5 bamboo, N aorta",
                "steps a turn is spread over",
            ),
            Param(
                "step", "m", "0.05 .. 0.2", "advance per step; fillet radius ~ step x fillet_steps"
            ),
        ),
        sources=(cat("STATE MACHINE GROWTH (Sezione 11)"),),
        notes=("Aorta: 1-2 direction changes with a wide fillet (radius about 30 mm, catalogue).",),
    ),
    Technique(
        slug="plexus",
        title="Plexus: connect points closer than a threshold (Sez. 12.1)",
        section="MODELLAZIONE A GRAFO (Sezione 12) — 1. Plexus Effect",
        summary=(
            "Every pair of points closer than d_max is joined by an edge: neural networks, "
            "molecules, spider webs, motion-graphics plexus, capillary meshes."
        ),
        keywords_en=(
            *kw("plexus", "neural network", "spider web", w=2.0),
            *kw(
                "cobweb", "network", "molecule", "neurons", "constellation", "connect nearby points"
            ),
        ),
        keywords_it=(
            *kw("plesso", "plexus", "rete neurale", "ragnatela", w=2.0),
            *kw("rete", "molecola", "neuroni", "costellazione"),
        ),
        tools=("scatter_points", "connect_points"),
        example=(
            Call(
                "scatter_points",
                {"mode": "box", "count": 300, "size": [1.0, 1.0, 1.0], "seed": 1, "name": "Cloud"},
            ),
            Call(
                "connect_points",
                {"points_object": "Cloud", "mode": "plexus", "d_max": 0.15, "name": "Plexus"},
            ),
        ),
        parameters=(
            Param("d_max", "m", "1.5-2 x the mean spacing (V/N)^(1/3)", "link threshold"),
            Param("max_neighbors", "-", "none, or 4-8", "cap on edges per point"),
        ),
        sources=(
            cat("MODELLAZIONE A GRAFO (Sezione 12)"),
            FACTS + ": KD-tree pairs ~400x faster than all pairs",
        ),
        notes=("The result is a wire graph: sweep_graph gives it thickness.",),
        family="graph",
    ),
    Technique(
        slug="delaunay",
        title="Delaunay triangulation: a mesh from points (Sez. 12.2)",
        section="MODELLAZIONE A GRAFO (Sezione 12) — 2. Triangolazione di Delaunay",
        summary=(
            "Triangles whose circumcircles contain no other point (the most regular "
            "triangulation): terrains from spot heights, meshes from laser scans and slices."
        ),
        keywords_en=(
            *kw(
                "delaunay",
                "triangulation",
                "mesh from points",
                "point cloud to mesh",
                "laser scan",
                w=2.0,
            ),
            *kw("scan", "terrain", w=1.5),
            *kw("triangulate", "lidar", "heightfield", "spot heights", "surface reconstruction"),
            *kw("point cloud", w=0.5),
        ),
        keywords_it=(
            *kw("delaunay", "triangolazione", "mesh da punti", w=2.0),
            *kw("scansione", "terreno", w=1.5),
            *kw("punti quota", "tac", "ricostruzione"),
            *kw("nuvola di punti", w=0.5),
        ),
        tools=("scatter_points", "connect_points"),
        example=(
            Call(
                "scatter_points",
                {
                    "mode": "box",
                    "count": 400,
                    "size": [2.0, 2.0, 0.2],
                    "seed": 3,
                    "name": "Heights",
                },
            ),
            Call(
                "connect_points",
                {"points_object": "Heights", "mode": "delaunay", "name": "Terrain"},
                "2D Delaunay in the XY plane, heights kept (delaunay_dim=3: tetrahedra edges).",
            ),
        ),
        parameters=(
            Param(
                "projection",
                "-",
                "XY (2.5D, heights kept)",
                "the catalogue triangulates in the plane",
            ),
        ),
        sources=(cat("MODELLAZIONE A GRAFO (Sezione 12)"), DELAUNAY_1934, QHULL_1996),
        notes=("A 2D Delaunay only suits height fields; closed scans need a 3D method.",),
        family="graph",
    ),
    Technique(
        slug="voronoi",
        title="Voronoi cells (scales, trabecular bone, foam; Sez. 12.3)",
        section="MODELLAZIONE A GRAFO (Sezione 12) — 3. Diagrammi di Voronoi",
        summary=(
            "Each cell holds the space closest to its seed; cell borders bisect Delaunay edges: "
            "reptile scales, trabecular (spongy) bone, corneal cells, foam and bubbles."
        ),
        keywords_en=(
            *kw("voronoi", "trabecular", "foam", "bubbles", "reptile scales", "fish scales", w=2.0),
            *kw("honeycomb", w=1.5),
            *kw(
                "cells",
                "cellular",
                "scales",
                "spongy bone",
                "cornea",
                "giraffe pattern",
                "cracked mud",
            ),
        ),
        keywords_it=(
            *kw("voronoi", "trabecolare", "schiuma", "bolle", "scaglie", w=2.0),
            *kw("nido d'ape", w=1.5),
            *kw("celle", "cellulare", "osso spugnoso", "cornea"),
        ),
        tools=("scatter_points", "connect_points"),
        example=(
            Call(
                "scatter_points",
                {"mode": "box", "count": 60, "size": [1.0, 1.0, 1.0], "seed": 2, "name": "Seeds"},
            ),
            Call(
                "connect_points",
                {
                    "points_object": "Seeds",
                    "mode": "voronoi",
                    "delaunay_dim": 3,
                    "gap": 0.01,
                    "name": "Foam",
                },
                "Closed convex cells clipped to the box, 1 cm apart.",
            ),
        ),
        parameters=(
            Param("seeds", "-", "50 .. 2000", "cells"),
            Param("cell size", "m", "about (V/N)^(1/3)", "follows from the seed count"),
        ),
        sources=(cat("MODELLAZIONE A GRAFO (Sezione 12)"), VORONOI_1908, QHULL_1996),
        family="graph",
    ),
    Technique(
        slug="minimum-spanning-tree",
        title="Minimum spanning tree (leaf veins, lightning; Sez. 12.4)",
        section="MODELLAZIONE A GRAFO (Sezione 12) — 4. Minimum Spanning Tree",
        summary=(
            "The shortest set of edges connecting every point without cycles (Kruskal): leaf "
            "veins, river networks, lightning, cracks in ceramics, capillary scaffolds."
        ),
        keywords_en=(
            *kw("minimum spanning tree", "spanning tree", "mst", "kruskal", w=2.0),
            *kw("leaf veins", "leaf venation", "lightning", "river network", w=2.0),
            *kw("cracks", "leaf", w=1.5),
            *kw("river", "crackle", "shortest network"),
        ),
        keywords_it=(
            *kw(
                "albero ricoprente minimo", "vene foglia", "nervature", "fulmine", "fulmini", w=2.0
            ),
            *kw("crepe", "foglia", w=1.5),
            *kw("fiumi", "rete fluviale", "venature"),
        ),
        tools=("scatter_points", "connect_points"),
        example=(
            Call(
                "scatter_points",
                {"mode": "box", "count": 500, "size": [1.0, 1.0, 0.0], "seed": 4, "name": "Nodes"},
            ),
            Call("connect_points", {"points_object": "Nodes", "mode": "mst", "name": "Veins"}),
            Call(
                "sweep_graph",
                {"graph_object": "Veins", "leaf_radius": 0.002, "join": False},
                "Veins thickening toward the root (Murray).",
            ),
        ),
        parameters=(Param("points", "-", "100 .. 10000", "nodes to connect"),),
        sources=(
            cat("MODELLAZIONE A GRAFO (Sezione 12)"),
            KRUSKAL_1956,
            FACTS + ": Delaunay + csgraph MST 34x faster than all-pairs Kruskal",
        ),
        notes=(
            "Every Euclidean MST lies inside the Delaunay graph; that is how it is computed fast.",
        ),
        family="graph",
    ),
    Technique(
        slug="graph-loft",
        title="Hybrid graph + kinematics: a coronary tree (Sez. 13)",
        section="SISTEMI IBRIDI: GRAFO + CINEMATICA (Sezione 13)",
        summary=(
            "The graph decides where and how things connect (space colonization, MST, Delaunay); "
            "kinematics decides the shape and thickness: every edge swept as a tube with "
            "rotation-minimizing frames, radii scaled at forks by Murray's law "
            "r_parent^3 = sum r_child^3 (symmetric fork: r_child = 0.794 r_parent)."
        ),
        keywords_en=(
            *kw("coronary tree", "coronary arteries", "graph loft", "sweep graph", "murray", w=2.0),
            *kw("coronary", "murray's law", w=2.0),
            *kw("bifurcation", "branching vessels", w=1.5),
            *kw("graph", "skeleton", "hybrid", "thick graph", "tubes along edges"),
        ),
        keywords_it=(
            *kw(
                "albero coronarico",
                "albero coronarico completo",
                "coronarie",
                "legge di murray",
                w=2.0,
            ),
            *kw("biforcazione", "vasi ramificati", w=1.5),
            *kw("grafo", "grafo loft", "scheletro", "ibrido"),
        ),
        tools=("build_coronary_tree", "sweep_graph"),
        example=(
            Call(
                "build_coronary_tree",
                {"name": "CoronaryTree"},
                "Attractors on the heart surface -> space colonization from the LAD, LCX and RCA "
                "ostia -> Murray radii -> one swept, joined mesh (heart=<name> grows it on "
                "yours; default: a heart-sized stand-in).",
            ),
            Call(
                "space_colonization",
                {
                    "attractor_count": 400,
                    "attractor_radii": [0.3, 0.3, 0.3],
                    "roots": [[0.0, 0.0, -0.35]],
                    "step": 0.03,
                    "name": "Tree",
                },
                "Any graph (space_colonization, connect_points) ...",
            ),
            Call(
                "sweep_graph",
                {"graph_object": "Tree", "root_radius": 0.02, "murray_exponent": 3.0},
                "... swept into tubes whose radii follow Murray's law.",
            ),
        ),
        parameters=(
            Param(
                "lad/lcx/rca_radius",
                "m",
                "0.00185 / 0.0017 / 0.00195 (Dodge 1992)",
                "proximal coronary radii (build_coronary_tree)",
            ),
            Param("root_radius", "m", "0.002", "sweep_graph: radius at a tree's root"),
            Param("murray_exponent", "-", "3 vessels; 2-2.5 plants", "r_p^n = sum r_c^n"),
        ),
        sources=(
            cat("SISTEMI IBRIDI: GRAFO + CINEMATICA (Sezione 13)"),
            MURRAY_1926,
            RUNIONS_2007,
            WANG_2008,
            ASE_2015,
        ),
        family="graph",
    ),
)

BY_SLUG: dict[str, Technique] = {t.slug: t for t in TECHNIQUES}

# --- the ambiguous-request question (catalogue, end of ANALISI RICHIESTA) ------------------------

QUESTION_IT = (
    "La forma ha una spine (asse principale)? Ha profili variabili lungo quell'asse? Ha influenze "
    "globali (gravità, attrattori)? Oppure parte da una nuvola di punti da connettere (grafo)?"
)
QUESTION_EN = (
    "Does the form have a spine (a main axis)? Does its profile vary along that axis? Do global "
    "influences act on it (gravity, attractors)? Or does it start from a point cloud to connect "
    "(a graph)?"
)
#: Where each answer leads: (question, technique slugs).
OPENING_QUESTIONS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    (
        "spine",
        "Does the form have a spine (a main axis / centre line)?",
        ("generalized-cylinder", "custom-section-sweep", "state-machine-growth", "double-helix"),
    ),
    (
        "profiles",
        "Does the cross-section vary along that axis (variable profiles, internal chambers)?",
        ("profile-loft", "anatomical-heart", "boolean-cavity"),
    ),
    (
        "influences",
        "Do global influences shape it (gravity, light, attractors, noise, growth)?",
        (
            "tropism",
            "noise-field",
            "space-colonization",
            "matrix-propagation",
            "differential-growth",
        ),
    ),
    (
        "graph",
        "Does it start from a point cloud whose points must be connected (a graph)?",
        ("plexus", "delaunay", "voronoi", "minimum-spanning-tree", "graph-loft"),
    ),
)

# --- matching ------------------------------------------------------------------------------------

# English and Italian words that carry no technique.
_STOP_WORDS = (
    "a an the of with along on to for and in into by from that this is it "
    "di del della dello dei degli delle da dal con su sul sulla un una uno il lo la i gli le "
    "e ed per nel nella al alla che"
)
_STOP = frozenset(_STOP_WORDS.split())


def _stem(word: str) -> str:
    """A crude stem shared by English and Italian plurals: 'chambers'/'chamber', 'camere'/
    'camera', 'eliche'/'elica', 'vasi'/'vaso' meet; good enough for keyword spotting."""
    w = word
    if len(w) > 4 and w.endswith("ies"):
        w = w[:-3] + "y"
    elif len(w) > 3 and w.endswith("s") and not w.endswith("ss"):
        w = w[:-1]
    if len(w) > 3 and w[-1] in "aeio":
        w = w[:-1]
    if len(w) > 3 and w.endswith(("ch", "gh")) and word[-1] in "aeio":
        w = w[:-1]  # Italian -che/-ghe plurals of -ca/-ga: 'eliche' -> 'elic'
    return w


def tokens(text: str) -> list[str]:
    """Lower-case, accent-free word stems of text, stop words dropped."""
    plain = unicodedata.normalize("NFKD", text.lower())
    plain = "".join(c for c in plain if not unicodedata.combining(c))
    return [_stem(w) for w in re.findall(r"[a-z0-9]+", plain) if w not in _STOP]


@dataclass
class Match:
    technique: Technique
    score: float
    matched: list[str] = field(default_factory=list)
    order: int = 0  # position in the catalogue, for ties


def _find(seq: list[str], sub: list[str]) -> list[tuple[int, int]]:
    n = len(sub)
    return [(i, i + n) for i in range(len(seq) - n + 1) if seq[i : i + n] == sub]


def rank(request: str) -> list[Match]:
    """Techniques whose keywords occur in the request, best first.

    A keyword scores its weight times its number of words (a phrase is stronger evidence than
    a word); a keyword whose every occurrence lies inside a longer matched keyword of the same
    technique does not count again ('helix' inside 'double helix'). Ties keep catalogue order.
    """
    toks = tokens(request)
    out: list[Match] = []
    for order, tech in enumerate(TECHNIQUES):
        hits: list[tuple[Keyword, list[tuple[int, int]]]] = []
        seen: set[tuple[str, ...]] = set()
        for k in tech.keywords:
            kt = tokens(k.text)
            if not kt or tuple(kt) in seen:
                continue
            spans = _find(toks, kt)
            if spans:
                seen.add(tuple(kt))
                hits.append((k, spans))
        score, matched = 0.0, []
        for k, spans in hits:
            covered = all(
                any(a <= s and e <= b and (b - a) > (e - s) for _, other in hits for a, b in other)
                for s, e in spans
            )
            if covered:
                continue
            score += k.weight * len(tokens(k.text))
            matched.append(k.text)
        if score > 0:
            out.append(Match(tech, score, matched, order))
    out.sort(key=lambda m: (-m.score, m.order))
    return out


def tool_names(techniques: tuple[Technique, ...] = TECHNIQUES) -> list[str]:
    """Every tool the catalogue names (example and fallback calls included), sorted."""
    names = {t for tech in techniques for t in tech.tools}
    names |= {c.tool for tech in techniques for c in (*tech.example, *tech.fallback)}
    return sorted(names)
