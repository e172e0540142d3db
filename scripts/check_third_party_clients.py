#!/usr/bin/env python3
"""The twins against the clients a lab already runs, installed from PyPI.

Starts `fabco twin` (the UR5e twin on the controller's own ports, the NatNet twin in unicast,
the RH-P12-RN(A) gripper twin on a pseudo-terminal) and checks, each with a third-party
client and nothing of the project's:

- ur_rtde's receive interface: the TCP pose, the joints and a timestamp that advances;
- ur_rtde's IO interface: an input integer register written, then read back through the twin
  (as the controller's `input_int_register_N` output, by a dozen-line RTDE reader below that
  follows UR's RTDE guide: ur_rtde's receive interface has no getter for input registers);
- the ROBOTIS DynamixelSDK (protocol 2.0): ping, a scan of the control table's EEPROM (model
  number, firmware, ID, baud rate, return delay, operating mode, protocol, limits), torque on,
  a goal position and the present position reaching it;
- a NatNet client (the `natnet` package) in unicast: both rigid bodies at about the twin's
  rate, with finite poses.

The addresses and values are the published ones (ROBOTIS e-manual for the RH-P12-RN(A), UR's
RTDE guide), not read from the project's code. Exit status 0 when every check passed.
"""

import argparse
import math
import os
import subprocess
import socket
import struct
import sys
import tempfile
import threading
import time
import tomllib

# ur_rtde connects to the controller's fixed ports.
RTDE_PORT, SCRIPT_PORT, DASHBOARD_PORT = 30004, 30002, 29999

# RH-P12-RN(A) control table (ROBOTIS e-manual), protocol 2.0.
MODEL_NUMBER = (0, 2)
FIRMWARE_VERSION = (6, 1)
ID = (7, 1)
BAUD_RATE = (8, 1)
RETURN_DELAY = (9, 1)
OPERATING_MODE = (11, 1)
PROTOCOL_TYPE = (13, 1)
TEMPERATURE_LIMIT = (31, 1)
MAX_POSITION_LIMIT = (48, 4)
MIN_POSITION_LIMIT = (52, 4)
TORQUE_ENABLE = 512
GOAL_POSITION = 564
PRESENT_POSITION = 580
RH_P12_RN_A_MODEL = 35073

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def start_twin(fabco, work):
    bench = os.path.join(work, "bench.toml")
    cmd = [
        fabco, "twin",
        "--rtde-port", str(RTDE_PORT),
        "--script-port", str(SCRIPT_PORT),
        "--dashboard-port", str(DASHBOARD_PORT),
        "--natnet-port", "0",
        "--gripper",
        "--write-bench", bench,
    ]
    log = open(os.path.join(work, "twin.log"), "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    deadline = time.time() + 30
    while not os.path.exists(bench):
        if proc.poll() is not None or time.time() > deadline:
            log.close()
            sys.exit("fabco twin did not start:\n" + open(log.name).read())
        time.sleep(0.1)
    with open(bench, "rb") as f:
        return proc, tomllib.load(f)


def read_int_output(name, port=RTDE_PORT):
    """One INT32 output variable of the controller over RTDE protocol 2 (UR's RTDE guide:
    request protocol version, setup outputs, start, one data package)."""
    def send(s, kind, payload=b""):
        s.sendall(struct.pack(">HB", 3 + len(payload), ord(kind)) + payload)

    def receive(s):
        head = b""
        while len(head) < 3:
            head += s.recv(3 - len(head))
        size, kind = struct.unpack(">HB", head)
        body = b""
        while len(body) < size - 3:
            body += s.recv(size - 3 - len(body))
        return chr(kind), body

    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        send(s, "V", struct.pack(">H", 2))
        assert receive(s) == ("V", b"\x01"), "protocol 2 refused"
        send(s, "O", struct.pack(">d", 10.0) + name.encode())
        kind, body = receive(s)
        assert kind == "O" and body[1:] == b"INT32", f"setup outputs answered {kind} {body!r}"
        send(s, "S")
        assert receive(s) == ("S", b"\x01"), "start refused"
        while True:
            kind, body = receive(s)
            if kind == "U":
                return struct.unpack(">Bi", body)[1]


def check_ur_rtde():
    import rtde_io
    import rtde_receive

    register = 18  # ur_rtde's IO interface writes registers 18-22 (the lower range)
    # The variables with a trailing empty name, as ur_rtde sends them (`timestamp,...,`).
    variables = ["timestamp", "actual_TCP_pose", "actual_q"]
    rec = rtde_receive.RTDEReceiveInterface("127.0.0.1", 125.0, variables)
    t0 = rec.getTimestamp()
    pose, q = rec.getActualTCPPose(), rec.getActualQ()
    check(len(pose) == 6 and all(math.isfinite(v) for v in pose), f"ur_rtde receive: TCP pose {pose}")
    check(0.1 < math.dist(pose[:3], (0, 0, 0)) < 1.5, "ur_rtde receive: the TCP within the arm's reach")
    check(len(q) == 6 and all(abs(v) < 2 * math.pi for v in q), f"ur_rtde receive: joints {q}")
    time.sleep(0.5)
    t1 = rec.getTimestamp()
    check(t1 > t0, f"ur_rtde receive: the timestamp advances ({t0:.3f} s -> {t1:.3f} s)")

    io = rtde_io.RTDEIOInterface("127.0.0.1")
    check(io.setInputIntRegister(register, 4242), f"ur_rtde IO: input_int_register_{register} = 4242 sent")
    time.sleep(0.3)
    back = read_int_output(f"input_int_register_{register}")
    check(back == 4242, f"ur_rtde IO: input_int_register_{register} read back through the twin: {back}")
    check(io.setStandardDigitalOut(3, True), "ur_rtde IO: a standard digital output set (its own recipe)")
    check(io.setSpeedSlider(0.5), "ur_rtde IO: the speed slider set (its own recipe)")
    check(io.setInputIntRegister(register, -7) and (time.sleep(0.3) or read_int_output(f"input_int_register_{register}") == -7),
          "ur_rtde IO: the register written again after the other recipes")
    io.disconnect()
    rec.disconnect()


def check_dynamixel(port, gripper_id):
    import dynamixel_sdk as dxl

    ph, pk = dxl.PortHandler(port), dxl.PacketHandler(2.0)
    check(ph.openPort() and ph.setBaudRate(57600), f"DynamixelSDK: {port} opened")
    model, result, error = pk.ping(ph, gripper_id)
    check(result == dxl.COMM_SUCCESS and error == 0, f"DynamixelSDK: ping id {gripper_id} ({pk.getTxRxResult(result)})")
    check(model == RH_P12_RN_A_MODEL, f"DynamixelSDK: model {model} from the ping")
    found = [i for i in range(0, 10) if pk.ping(ph, i)[1] == dxl.COMM_SUCCESS]
    check(found == [gripper_id], f"DynamixelSDK: a scan of ids 0-9 finds {found}")

    def read(addr_len):
        addr, n = addr_len
        f = {1: pk.read1ByteTxRx, 2: pk.read2ByteTxRx, 4: pk.read4ByteTxRx}[n]
        value, result, error = f(ph, gripper_id, addr)
        check(result == dxl.COMM_SUCCESS and error == 0, f"DynamixelSDK: read {n} byte(s) at {addr}")
        return value

    table = {name: read(a) for name, a in [
        ("model number", MODEL_NUMBER), ("firmware", FIRMWARE_VERSION), ("id", ID),
        ("baud rate", BAUD_RATE), ("return delay", RETURN_DELAY), ("operating mode", OPERATING_MODE),
        ("protocol", PROTOCOL_TYPE), ("temperature limit", TEMPERATURE_LIMIT),
        ("max position", MAX_POSITION_LIMIT), ("min position", MIN_POSITION_LIMIT)]}
    print(f"     EEPROM: {table}")
    check(table["model number"] == RH_P12_RN_A_MODEL, "DynamixelSDK: model number at address 0")
    check(table["firmware"] > 0, "DynamixelSDK: a firmware version at address 6")
    check(table["id"] == gripper_id, "DynamixelSDK: the ID at address 7")
    check(table["baud rate"] in range(0, 8), "DynamixelSDK: a baud-rate code at address 8")
    check(table["protocol"] == 2, "DynamixelSDK: protocol 2 at address 13")
    check(0 < table["temperature limit"] <= 100, "DynamixelSDK: a temperature limit at address 31")
    lo, hi = table["min position"], table["max position"]
    check(lo < hi, f"DynamixelSDK: position limits {lo} < {hi}")

    result, error = pk.write1ByteTxRx(ph, gripper_id, TORQUE_ENABLE, 1)
    check(result == dxl.COMM_SUCCESS and error == 0, "DynamixelSDK: torque on")
    result, error = pk.write1ByteTxRx(ph, gripper_id, ID[0], gripper_id)
    check(result != dxl.COMM_SUCCESS or error != 0, "DynamixelSDK: the EEPROM is locked while the torque is on")
    goal = lo + (hi - lo) // 2
    result, error = pk.write4ByteTxRx(ph, gripper_id, GOAL_POSITION, goal)
    check(result == dxl.COMM_SUCCESS and error == 0, f"DynamixelSDK: goal position {goal}")
    present, deadline = None, time.time() + 10
    while time.time() < deadline:
        present, result, _ = pk.read4ByteTxRx(ph, gripper_id, PRESENT_POSITION)
        if result == dxl.COMM_SUCCESS and abs(present - goal) <= 10:
            break
        time.sleep(0.1)
    check(present is not None and abs(present - goal) <= 10, f"DynamixelSDK: present position {present} reaches the goal {goal}")
    pk.write1ByteTxRx(ph, gripper_id, TORQUE_ENABLE, 0)
    ph.closePort()


def check_natnet(server, command_port, rate_hz):
    from natnet import NatNetClient

    frames, lock = [], threading.Lock()

    def on_frame(frame):
        with lock:
            frames.append((time.time(), frame))

    client = NatNetClient(server_ip_address=server, local_ip_address="127.0.0.1",
                          command_port=command_port, use_multicast=False)
    client.on_data_frame_received_event.handlers.append(on_frame)
    client.connect(5.0)
    client.run_async()
    time.sleep(2.0)
    client.stop_async()
    client.shutdown()
    with lock:
        got = list(frames)
    check(len(got) > 10, f"natnet (unicast): {len(got)} frames in 2 s")
    if len(got) < 2:
        return
    rate = (len(got) - 1) / (got[-1][0] - got[0][0])
    check(0.5 * rate_hz < rate < 1.5 * rate_hz, f"natnet: {rate:.0f} Hz against the twin's {rate_hz:.0f} Hz")
    bodies = got[-1][1].rigid_bodies
    check(len(bodies) == 2, f"natnet: {len(bodies)} rigid bodies in a frame")
    for b in bodies:
        q_norm = math.sqrt(sum(v * v for v in b.rot))
        finite = all(math.isfinite(v) for v in (*b.pos, *b.rot))
        check(finite and abs(q_norm - 1) < 1e-3 and math.dist(b.pos, (0, 0, 0)) < 5,
              f"natnet: body {b.id_num} at {tuple(round(v, 3) for v in b.pos)} m, |q| {q_norm:.4f}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fabco", required=True, help="the fabco binary")
    a = p.parse_args()
    work = tempfile.mkdtemp()
    proc, bench = start_twin(a.fabco, work)
    try:
        check_ur_rtde()
        check_dynamixel(bench["gripper"]["port"], bench["gripper"]["id"])
        natnet = bench["mocap"]["natnet"]
        check_natnet(natnet["server"], natnet["command_port"], bench["mocap"]["rate_hz"])
    finally:
        proc.terminate()
        proc.wait(10)
    if failures:
        sys.exit(f"{len(failures)} check(s) failed: " + "; ".join(failures))
    print("every third-party client check passed")


if __name__ == "__main__":
    main()
