"""Lab 01, correct in another style: plain Python loops and lists, results returned as lists
or as (3, 1) columns, R^T R computed entry by entry."""

import math


def rotation_from_axes(x_axis, y_axis, z_axis):
    axes = [list(x_axis), list(y_axis), list(z_axis)]
    return [[axes[j][i] for j in range(3)] for i in range(3)]  # axes as columns


def _matvec(M, v):
    return [sum(M[i][j] * v[j] for j in range(3)) for i in range(3)]


def body_to_world(R_world_body, v_body):
    return [[x] for x in _matvec(R_world_body.tolist(), list(v_body))]  # a (3, 1) column


def body_axis_in_world(R_world_body, axis):
    return [R_world_body[i][axis] for i in range(3)]


def world_to_body(R_world_body, v_world):
    RT = [[R_world_body[j][i] for j in range(3)] for i in range(3)]
    return _matvec(RT, list(v_world))


def relative_rotation(R_world_a, R_world_b):
    return [[sum(R_world_a[k][i] * R_world_b[k][j] for k in range(3)) for j in range(3)]
            for i in range(3)]


def _det(M):
    return (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1])
            - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0])
            + M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]))


def is_rotation_matrix(R):
    M = [[float(x) for x in row] for row in R]
    for i in range(3):
        for j in range(3):
            dot = sum(M[k][i] * M[k][j] for k in range(3))
            if not math.isfinite(dot) or abs(dot - (1.0 if i == j else 0.0)) > 1e-9:
                return False
    return abs(_det(M) - 1.0) <= 1e-9
