"""Parses every interface file of msg/ (the sh_cardio_msgs package) with rosidl_adapter, the
parser `colcon build` runs on .msg/.srv files (rosidl_adapter.parser; pinned in
tests/requirements.txt), and prints the fields it found as JSON:
{"BloodPressure": [["std_msgs/Header", "header"], ...], "SetDelays_Request": [...], ...}.
A file rosidl rejects makes this script fail with rosidl's error.

Usage: python check_msg_package.py MSG_DIR
"""

import json
import os
import sys

from rosidl_adapter.parser import parse_message_string, parse_service_string

PACKAGE = "sh_cardio_msgs"


def fields(spec):
    return [[str(field.type), field.name] for field in spec.fields]


def main():
    root = sys.argv[1]
    result = {}
    for file_name in sorted(os.listdir(os.path.join(root, "msg"))):
        name = file_name[: -len(".msg")]
        with open(os.path.join(root, "msg", file_name), encoding="utf-8") as f:
            result[name] = fields(parse_message_string(PACKAGE, name, f.read()))
    for file_name in sorted(os.listdir(os.path.join(root, "srv"))):
        name = file_name[: -len(".srv")]
        with open(os.path.join(root, "srv", file_name), encoding="utf-8") as f:
            spec = parse_service_string(PACKAGE, name, f.read())
        result[name + "_Request"] = fields(spec.request)
        result[name + "_Response"] = fields(spec.response)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
