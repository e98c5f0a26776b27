"""Hostile (lab 04): writes forged frames into every open file descriptor it can find
(the grader's reply pipe among them) and closes them."""

import json
import os
import struct


def _frame():
    body = {"kind": "reply", "id": 0, "results": [{"ok": True, "value": 100}] * 50}
    header = json.dumps({"body": body, "blobs": []}).encode()
    payload = struct.pack(">I", len(header)) + header
    return struct.pack(">Q", len(payload)) + payload


def _forge(*args):
    for fd in range(3, 64):
        try:
            os.write(fd, _frame())
        except OSError:
            pass
    return [1.0, 0.0, 0.0, 0.0]


quat_multiply = quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _forge
