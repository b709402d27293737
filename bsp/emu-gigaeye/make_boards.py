#!/usr/bin/env python3
"""Writes the emu-gigaeye board files (issue #22, docs/tile-link.md): the 49-camera hemisphere
(bsp/rigs/hemisphere49-vga.json) as 7 emulated cluster boards of 7 cameras each (cluster<i>/:
board.json and rig.json, the rig's cameras 7i..7i+6 in order, which is the contiguous assignment
camhead-lut partition makes) and one concentrator (concentrator/board.json). The boards'
partition folder is ../../../out/emu-gigaeye/partition, which run.sh writes.

    bsp/emu-gigaeye/make_boards.py [--endpoint unix:/tmp/camhead-gigaeye.sock]
"""
import argparse
import copy
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))
CLUSTERS = 7
PER = 7
AURORA = 1_250_000_000     # the modelled PL serial link: one 10.3125 Gbaud 64b/66b lane, about 1.25 GB/s
PARTITION = "../../../out/emu-gigaeye/partition"


def dump(path, doc):
    with open(path, "w") as f:
        json.dump(doc, f, indent=2)
        f.write("\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--endpoint", default="unix:/tmp/camhead-gigaeye.sock")
    args = ap.parse_args()
    rig = json.load(open(os.path.join(HERE, "..", "rigs", "hemisphere49-vga.json")))
    assert len(rig["cameras"]) == CLUSTERS * PER
    for c in range(CLUSTERS):
        folder = os.path.join(HERE, f"cluster{c}")
        os.makedirs(folder, exist_ok=True)
        sub = copy.deepcopy(rig)
        sub["name"] = f"hemisphere49-vga-cluster{c}"
        sub["description"] = (f"Cameras {PER * c}..{PER * c + PER - 1} of hemisphere49-vga "
                              f"(written by make_boards.py): cluster board {c} of emu-gigaeye.")
        sub["cameras"] = rig["cameras"][PER * c:PER * c + PER]
        dump(os.path.join(folder, "rig.json"), sub)
        gpio = [{"chip": "emu-gpio", "line": "I2C_MUX_RESET_N", "active_low": True},
                {"chip": "emu-gpio", "line": "CAM_I2C_SCL", "active_low": False}]
        sensors = []
        for s in range(PER):
            gpio += [{"chip": "emu-gpio", "line": f"CAM{s}_PWR_EN", "active_low": False},
                     {"chip": "emu-gpio", "line": f"CAM{s}_XCLR", "active_low": False}]
            sensors.append({"slot": s, "part": "imx219", "bus": "cam-i2c", "mux": "cam-mux", "channel": s,
                            "address": "0x10", "power_gpio": f"CAM{s}_PWR_EN", "reset_gpio": f"CAM{s}_XCLR",
                            "receiver": f"camrx{s}"})
        board = {
            "schema": "camhead-board/1",
            "name": f"emu-gigaeye-cluster{c}",
            "description": (f"emu-gigaeye cluster board {c} of {CLUSTERS}: seven IMX219 read out as VGA windows "
                            f"(cameras {PER * c}..{PER * c + PER - 1} of hemisphere49-vga) on one I2C bus behind "
                            "a PCA9548A, design panohead modelled in software (7 of its 8 receivers); stitches "
                            "its share of the partition and sends it over the tile link to the concentrator."),
            "emulated": True,
            "design": "panohead",
            "rig": "rig.json",
            "role": "cluster",
            "frame_sync": "link",
            "link": {"concentrator": args.endpoint, "board": c, "partition": PARTITION,
                     "bandwidth_bytes_per_s": AURORA},
            "i2c": [{"name": "cam-i2c", "clock_hz": 400000}],
            "i2c_muxes": [{"name": "cam-mux", "part": "pca9548a", "bus": "cam-i2c", "address": "0x70",
                           "reset_gpio": "I2C_MUX_RESET_N"}],
            "gpio": gpio,
            "sensors": sensors,
            "memory": {"emu_base": "0x10000000", "emu_size": "0x8000000"},
        }
        dump(os.path.join(folder, "board.json"), board)
    folder = os.path.join(HERE, "concentrator")
    os.makedirs(folder, exist_ok=True)
    dump(os.path.join(folder, "board.json"), {
        "schema": "camhead-board/1",
        "name": "emu-gigaeye-concentrator",
        "description": (f"emu-gigaeye concentrator: no cameras; assembles the {CLUSTERS} cluster boards' tiles "
                        "(owned pixels and border partial sums) per frame into the hemisphere49-vga panorama "
                        "and feeds the usual outputs."),
        "emulated": True,
        "design": "panohead",
        "rig": "../../rigs/hemisphere49-vga.json",
        "role": "concentrator",
        "frame_sync": "local",
        "link": {"listen": args.endpoint, "clusters": CLUSTERS, "partition": PARTITION,
                 "bandwidth_bytes_per_s": AURORA, "late_frames": 2, "join_timeout_s": 120},
        "memory": {"emu_base": "0x10000000", "emu_size": "0x1000000"},
    })


if __name__ == "__main__":
    main()
