"""What the paper's own figures show, for the box beside each reproduction.

The paper's scan (/work/shared/paper/) holds its text and captions but no images, so each
figure is described by its caption, the axes its caption and text name, and what its text
reads off it; the box says that the ranges are the text's, not read from an image. These
are the paper's words, not study values.
"""

from __future__ import annotations

__all__ = ["PAPER_FIGURES", "paper_box"]

#: Figure number -> (the paper's caption, the axes it names, what the text reads off it).
PAPER_FIGURES = {
    "2-4": (
        "Figures 2-4: Posture diagram during flight phase; Joint angles of the hopping robot; Control input "
        "of the hip point",
        "Fig. 3: joint angles (deg) against t (s) over T = 0.5 s; Fig. 4: joint rates u1, u2 (rad/s) against "
        "t (s), bounded by 6 rad/s; Fig. 2: stick figures of the postures",
        "the ankle ranges over about 48 to 205 deg, the largest of the three; the body swings between about "
        "-16 and 5 deg, gently; the foot's joint first rises, then falls; a control that would exceed its "
        "limit runs along it",
    ),
    "5": (
        "Figure 5: Maximum flight time vs. initial angular momentum",
        "maximum flight time T (s) against P0 (kg m^2/s)",
        "T_max falls as P0 grows, roughly exponentially for P0 < 0.01; at P0 = 0 any flight time",
    ),
    "6": (
        "Figure 6: Performance index vs. initial angular momentum",
        "energy J against P0 (kg m^2/s), one curve per flight time",
        "J grows with P0, approximately along a straight line",
    ),
    "7": (
        "Figure 7: Performance indicator J vs. flight time T",
        "energy J against the flight time T (s) at P0 = 0",
        "J falls as T grows, sharply below 0.5 s",
    ),
    "8-9": (
        "Figures 8-9: Trajectory of tip of the foot at different flight times; Posture diagram during "
        "flight phase at T = 0.1",
        "Fig. 8: the toe's height (m) against t (s), one curve per flight time; Fig. 9: stick figures at T = 0.1 s",
        "shorter flights lower the height and the horizontal distance; at the shortest the toe is below the "
        "ground in the first 0.02 s (a collision)",
    ),
}


def paper_box(number: str) -> str:
    """The plain text beside our reproduction of the paper's figure ``number``."""
    caption, axes, says = PAPER_FIGURES[number]
    return (
        f"The paper's {caption}. Axes: {axes}. Its text reads: {says}. (The paper's images are not "
        "available here: ranges are the text's.)"
    )
