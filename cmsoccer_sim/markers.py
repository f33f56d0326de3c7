"""What the overhead camera sees on top of each robot (the sim-vision contract).

Every robot: a black top of radius ROBOT_RADIUS with a team-colour dot in the
centre. Patterned robots (our team) also carry an id bar across the front:
a rectangle whose colour names the robot id and whose long axis is
perpendicular to the heading, so that heading = direction from the centre dot
to the bar. The ball is orange. Colours are RGB 0..255.
"""
from __future__ import annotations

FIELD_RGB = (255, 255, 255)  # the renderer's clear colour: the floor is not drawn
WALL_RGB = (110, 110, 110)
GOAL_RGB = (70, 70, 70)
TOP_RGB = (20, 20, 20)
BALL_RGB = (255, 120, 0)
TEAM_RGB = {"yellow": (255, 230, 0), "blue": (0, 110, 255)}
ID_RGB = (
    (240, 20, 20),     # 0 red
    (255, 40, 255),    # 1 magenta
    (0, 240, 240),     # 2 cyan
    (150, 255, 80),    # 3 lime
    (150, 40, 255),    # 4 violet
)

TEAM_DOT_RADIUS = 0.025   # m
BAR_OFFSET = 0.035        # m, bar centre ahead of the robot centre
BAR_LENGTH = 0.080        # m, across the robot (perpendicular to heading)
BAR_WIDTH = 0.018         # m, along the heading
MARKER_THICKNESS = 0.002  # m
