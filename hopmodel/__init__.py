"""The three-link hopper in its flight phase: parameters, kinematics, momentum, scenarios.

The model is ``docs/model.md``; the paper is Ni and Meng, "Optimal
motion planning of hopping robot based on pseudospectral method during flight
phase". Angles are in rad inside the code (scenarios also hold degrees, named
``*_deg``); everything else is SI.
"""

from .ballistics import (
    com_trajectory,
    toe_height,
    toe_height_expression,
    toe_height_from_states,
    toe_position_from_states,
    vy0,
    yG0,
)
from .kinematics import POINT_NAMES, com, link_angles, positions, toe, toe_rel_com
from .momentum import Delta, angular_momentum, dynamics
from .params import HopperParams
from .scenarios import Scenario, flight_ocp, paper_scenario, paper_scenarios

__all__ = [
    "HopperParams",
    "POINT_NAMES",
    "link_angles",
    "positions",
    "com",
    "toe",
    "toe_rel_com",
    "Delta",
    "angular_momentum",
    "dynamics",
    "yG0",
    "vy0",
    "com_trajectory",
    "toe_height",
    "toe_height_from_states",
    "toe_position_from_states",
    "toe_height_expression",
    "Scenario",
    "paper_scenario",
    "paper_scenarios",
    "flight_ocp",
]
