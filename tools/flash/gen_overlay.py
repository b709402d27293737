#!/usr/bin/env python3
"""Generate a board's device-tree overlay (.dtso) from the PL design manifest,
the board file and the board's overlay.json (Python 3, standard library only).

Inputs, all data, nothing hand-copied:
  fpga-bitstreams/<design>/design.json  instances (base, size, irq), capabilities
  bsp/<board>/board.json                UIO names, GPIO line names, I2C bus and mux,
                                        u-dma-buf name, bitstream file name
  bsp/<board>/overlay.json              the SoC placement: PL base, IRQ_F2P SPI base,
                                        the Xilinx AXI IIC / AXI GPIO offsets, DMA sizes

Address rule (one mechanism for every board): the manifest is the Zynq-7000
M_AXI_GP0 map; its origin is the sysid instance (the identity contract puts it
first). Each instance keeps its offset from the origin: address = pl.base +
(instance.base - origin). Interrupts: the manifest's irq is a Zynq-7000 GIC SPI
number, IRQ_F2P[n] = SPI 29 + n; on the board it becomes SPI pl.f2p_spi_base + n
(ZynqMP pl_ps_irq0[n] = SPI 89 + n).

  gen_overlay.py --design DIR --board DIR --out FILE.dtso   write the overlay
  gen_overlay.py --design DIR --board DIR --check FILE.dtso exit 1 if FILE differs
"""

import argparse
import json
import sys
from pathlib import Path

ZYNQ7000_GP0 = "Zynq-7000 M_AXI_GP0"
ZYNQ7000_F2P_SPI_BASE = 29
F2P_LINES = 8  # IRQ_F2P[0..7] as wired by the design (the first eight PL interrupts)
MiB = 1 << 20


class GenError(Exception):
    pass


def num(value, where):
    if isinstance(value, bool):
        raise GenError(f"{where}: expected a number, got {value!r}")
    if isinstance(value, int):
        return value
    if isinstance(value, str):
        try:
            return int(value, 0)
        except ValueError:
            pass
    raise GenError(f"{where}: expected a number or \"0x..\" string, got {value!r}")


def load(path):
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        raise GenError(f"{path}: {e}") from e


def need(obj, key, where):
    if not isinstance(obj, dict) or key not in obj:
        raise GenError(f"{where}: missing \"{key}\"")
    return obj[key]


def cells(value, count):
    if count == 1:
        if value >> 32:
            raise GenError(f"0x{value:x} does not fit one 32-bit cell")
        return f"0x{value:x}"
    return f"0x{value >> 32:x} 0x{value & 0xFFFFFFFF:x}"


def align_up(value, alignment):
    return (value + alignment - 1) // alignment * alignment


class Overlay:
    def __init__(self, design_dir, board_dir):
        self.design_dir = Path(design_dir)
        self.board_dir = Path(board_dir)
        self.design_file = self.design_dir / "design.json"
        self.board_file = self.board_dir / "board.json"
        self.overlay_file = self.board_dir / "overlay.json"
        self.design = load(self.design_file)
        self.board = load(self.board_file)
        self.spec = load(self.overlay_file)
        self.check_inputs()

    # --- inputs ------------------------------------------------------------------

    def check_inputs(self):
        d, b, s = self.design, self.board, self.spec
        if need(b, "design", self.board_file) != need(d, "name", self.design_file):
            raise GenError(f"{self.board_file}: design \"{b['design']}\" is not {d['name']}")
        space = need(d, "address_space", self.design_file)
        if space.get("name") != ZYNQ7000_GP0:
            raise GenError(f"{self.design_file}: address_space \"{space.get('name')}\": "
                           f"only the {ZYNQ7000_GP0} map is understood")
        if s.get("schema") != "camhead-overlay/1":
            raise GenError(f"{self.overlay_file}: schema must be \"camhead-overlay/1\"")
        self.soc = need(s, "soc", self.overlay_file)
        if self.soc not in ("zynq-7000", "zynqmp"):
            raise GenError(f"{self.overlay_file}: soc \"{self.soc}\" (known: zynq-7000, zynqmp)")
        self.addr_cells = 1 if self.soc == "zynq-7000" else 2
        pl = need(s, "pl", self.overlay_file)
        self.pl_base = num(need(pl, "base", "pl"), f"{self.overlay_file}: pl.base")
        self.f2p_base = num(need(pl, "f2p_spi_base", "pl"), f"{self.overlay_file}: pl.f2p_spi_base")
        self.clock_hz = num(need(pl, "clock_hz", "pl"), f"{self.overlay_file}: pl.clock_hz")
        # The base trees are built without -@, so the GIC cannot be referenced by label;
        # its phandle in the base tree is data here, and tests/bsp checks it against the .dtb.
        gic = need(pl, "gic", f"{self.overlay_file}: pl")
        self.gic_path = need(gic, "path", "pl.gic")
        self.gic_phandle = num(need(gic, "phandle", "pl.gic"), f"{self.overlay_file}: pl.gic.phandle")
        axi_hz = d.get("capabilities", {}).get("axi_clock_hz")
        if axi_hz is not None and axi_hz != self.clock_hz:
            raise GenError(f"{self.overlay_file}: pl.clock_hz {self.clock_hz} differs from the "
                           f"design's axi_clock_hz {axi_hz}")

        instances = need(d, "instances", self.design_file)
        sysid = [i for i in instances if i.get("name") == "sysid"]
        if not sysid:
            raise GenError(f"{self.design_file}: no sysid instance (the map's origin)")
        self.origin = num(sysid[0]["base"], "sysid.base")
        uio = b.get("ip", {})
        self.instances = []
        used_f2p = {}
        for inst in instances:
            name = inst["name"]
            base = num(inst["base"], f"{name}.base")
            size = num(inst["size"], f"{name}.size")
            if base < self.origin:
                raise GenError(f"{self.design_file}: {name} at 0x{base:x} is below sysid")
            f2p = None
            if inst.get("irq") is not None:
                f2p = num(inst["irq"], f"{name}.irq") - ZYNQ7000_F2P_SPI_BASE
                if not 0 <= f2p < F2P_LINES:
                    raise GenError(f"{self.design_file}: {name}: irq {inst['irq']} is not one of "
                                   f"IRQ_F2P[0..7] (SPI {ZYNQ7000_F2P_SPI_BASE}.."
                                   f"{ZYNQ7000_F2P_SPI_BASE + F2P_LINES - 1})")
                used_f2p[f2p] = name
            if name not in uio or "uio" not in uio[name]:
                raise GenError(f"{self.board_file}: $.ip.{name}: no UIO name for instance {name}")
            self.instances.append({
                "name": name, "ip": inst["ip"], "uio": uio[name]["uio"],
                "addr": self.pl_base + (base - self.origin), "size": size, "f2p": f2p})
        extra = set(uio) - {i["name"] for i in self.instances}
        if extra:
            raise GenError(f"{self.board_file}: $.ip names instances the design lacks: "
                           f"{', '.join(sorted(extra))}")

        per = need(s, "peripherals", self.overlay_file)
        self.i2c = self.peripheral(per, "i2c")
        self.gpio = self.peripheral(per, "gpio")
        if self.i2c.get("f2p") is not None:
            if self.i2c["f2p"] in used_f2p:
                raise GenError(f"{self.overlay_file}: peripherals.i2c.f2p {self.i2c['f2p']} is "
                               f"used by {used_f2p[self.i2c['f2p']]}")
        regions = [(i["addr"], i["size"], i["name"]) for i in self.instances]
        regions += [(self.i2c["addr"], self.i2c["size"], "i2c"),
                    (self.gpio["addr"], self.gpio["size"], "gpio")]
        regions.sort()
        for (a0, s0, n0), (a1, _, n1) in zip(regions, regions[1:]):
            if a0 + s0 > a1:
                raise GenError(f"{self.overlay_file}: {n0} and {n1} overlap")

        buses = {bus["name"]: bus for bus in b.get("i2c", [])}
        bus = buses.get(self.i2c.get("bus"))
        if bus is None:
            raise GenError(f"{self.overlay_file}: peripherals.i2c.bus \"{self.i2c.get('bus')}\" "
                           f"is not an I2C bus of {self.board_file}")
        device = bus.get("device", "")
        if not device.startswith("/dev/i2c-") or not device[9:].isdigit():
            raise GenError(f"{self.board_file}: I2C bus {bus['name']}: device \"{device}\" is "
                           f"not /dev/i2c-N")
        self.i2c_index = int(device[9:])
        self.i2c_clock = bus.get("clock_hz", 100000)
        self.muxes = [m for m in b.get("i2c_muxes", []) if m.get("bus") == bus["name"]]
        self.lines = [g["line"] for g in b.get("gpio", []) if g.get("chip") == self.gpio.get("chip")]
        if not self.lines:
            raise GenError(f"{self.board_file}: no GPIO line on chip \"{self.gpio.get('chip')}\"")
        if len(self.lines) > 32:
            raise GenError(f"{self.board_file}: {len(self.lines)} lines do not fit one AXI GPIO channel")
        self.sensors = b.get("sensors", [])
        self.udmabuf = need(need(b, "memory", self.board_file), "udmabuf", f"{self.board_file}: $.memory")
        self.bitstream = need(b, "bitstream", self.board_file)

        dma = need(s, "dma", self.overlay_file)
        # The regions are camhead-diag budget's (its --overlay-dma output for the mode the
        # board is sized for); tests/bsp checks them against the firmware's allocations.
        regions = need(dma, "regions", f"{self.overlay_file}: $.dma")
        if not isinstance(regions, list) or not regions:
            raise GenError(f"{self.overlay_file}: $.dma.regions: not a non-empty list")
        self.dma_parts = [
            (need(r, "name", f"{self.overlay_file}: $.dma.regions[{i}]"),
             num(need(r, "count", f"{self.overlay_file}: $.dma.regions[{i}]"), "count"),
             num(need(r, "bytes", f"{self.overlay_file}: $.dma.regions[{i}]"), "bytes"))
            for i, r in enumerate(regions)
        ]
        self.dma_size = align_up(sum(n * align_up(b_, 4096) for _, n, b_ in self.dma_parts), MiB)

    def peripheral(self, per, key):
        p = dict(need(per, key, f"{self.overlay_file}: peripherals"))
        p["addr"] = self.pl_base + num(p["offset"], f"peripherals.{key}.offset")
        p["size"] = num(p["size"], f"peripherals.{key}.size")
        return p

    # --- output ------------------------------------------------------------------

    def reg(self, addr, size):
        return f"<{cells(addr, self.addr_cells)} {cells(size, self.addr_cells)}>"

    def irq_lines(self, w, indent, f2p):
        w(f"{indent}interrupt-parent = <{self.gic_phandle}>; // {self.gic_path} in the base tree")
        w(f"{indent}interrupts = <0 {self.f2p_base + f2p} 4>; // IRQ_F2P[{f2p}], level high")

    def render(self):
        out = []
        w = out.append
        rel = lambda p: p.as_posix()
        w(f"// {self.board.get('name')}: device-tree overlay for PL design {self.design['name']} "
          f"{self.design['version']} on {self.soc}.")
        w("// GENERATED by tools/flash/gen_overlay.py from")
        w(f"//   {rel(self.design_file)}, {rel(self.board_file)}, {rel(self.overlay_file)}.")
        w("// Do not edit: change those files; the build regenerates it and tests/bsp checks this copy.")
        w("//")
        w(f"// Addresses: manifest base - 0x{self.origin:08x} (sysid) + 0x{self.pl_base:08x}; "
          f"IRQ_F2P[n] = GIC SPI {self.f2p_base} + n.")
        w("// UIO nodes bind to uio_pdrv_genirq with bootargs uio_pdrv_genirq.of_id=generic-uio;")
        w("// the UIO name is the node name. Targets are paths: the base trees carry no __symbols__.")
        w("/dts-v1/;")
        w("/plugin/;")
        w("")
        w("/ {")
        w("\tfragment@0 {")
        w("\t\ttarget-path = \"/fpga-full\";")
        w("\t\t__overlay__ {")
        w(f"\t\t\tfirmware-name = \"{self.bitstream}\";")
        w("\t\t};")
        w("\t};")
        w("")
        w("\tfragment@1 {")
        w("\t\ttarget-path = \"/axi\";")
        w("\t\t__overlay__ {")
        w(f"\t\t\t#address-cells = <{self.addr_cells}>; // as in the base tree's /axi")
        w(f"\t\t\t#size-cells = <{self.addr_cells}>;")
        w("\t\t\t// The PL fabric clock FCLK0 / pl_clk0 as set up by the FSBL; a fixed clock")
        w("\t\t\t// because the base trees have no symbols to reference the PS clock controller.")
        w("\t\t\tcamhead_pl_clk: camhead-pl-clk {")
        w("\t\t\t\tcompatible = \"fixed-clock\";")
        w("\t\t\t\t#clock-cells = <0>;")
        w(f"\t\t\t\tclock-frequency = <{self.clock_hz}>;")
        w("\t\t\t\tclock-output-names = \"camhead_pl_clk0\";")
        w("\t\t\t};")
        for inst in self.instances:
            w("")
            w(f"\t\t\t// {inst['name']} ({inst['ip']}), manifest 0x{inst['addr'] - self.pl_base + self.origin:08x}")
            w(f"\t\t\t{inst['uio']}@{inst['addr']:x} {{")
            w(f"\t\t\t\tcompatible = \"camhead,{self.design['name']}-{inst['ip']}\", \"generic-uio\";")
            w(f"\t\t\t\treg = {self.reg(inst['addr'], inst['size'])};")
            if inst["f2p"] is not None:
                self.irq_lines(w, "\t\t\t\t", inst["f2p"])
            w("\t\t\t};")
        self.render_gpio(w)
        self.render_i2c(w)
        w("\t\t};")
        w("\t};")
        w("")
        self.render_dma(w)
        w("")
        w("\tfragment@3 {")
        w("\t\ttarget-path = \"/aliases\";")
        w("\t\t__overlay__ {")
        w(f"\t\t\ti2c{self.i2c_index} = \"/axi/i2c@{self.i2c['addr']:x}\"; // {self.i2c['bus']}: /dev/i2c-{self.i2c_index}")
        w("\t\t};")
        w("\t};")
        w("};")
        return "\n".join(out) + "\n"

    def render_gpio(self, w):
        g = self.gpio
        w("")
        w(f"\t\t\t// {g['chip']}: Xilinx AXI GPIO, all outputs, driven low at probe (sensors off,")
        w("\t\t\t// in reset, switch in reset) until camheadd sequences them.")
        w(f"\t\t\tcamhead_gpio: gpio@{g['addr']:x} {{")
        w("\t\t\t\tcompatible = \"xlnx,xps-gpio-1.00.a\";")
        w(f"\t\t\t\treg = {self.reg(g['addr'], g['size'])};")
        w("\t\t\t\tclocks = <&camhead_pl_clk>;")
        w("\t\t\t\tgpio-controller;")
        w("\t\t\t\t#gpio-cells = <2>;")
        w(f"\t\t\t\tlabel = \"{g['chip']}\";")
        w(f"\t\t\t\txlnx,gpio-width = <{len(self.lines)}>;")
        w("\t\t\t\txlnx,all-outputs = <1>;")
        w("\t\t\t\txlnx,dout-default = <0x0>;")
        w("\t\t\t\txlnx,tri-default = <0x0>;")
        w("\t\t\t\tgpio-line-names = " + ",\n\t\t\t\t\t".join(f"\"{n}\"" for n in self.lines) + ";")
        w("\t\t\t};")

    def render_i2c(self, w):
        i = self.i2c
        w("")
        w(f"\t\t\t// {i['bus']}: Xilinx AXI IIC.")
        w(f"\t\t\tcamhead_i2c: i2c@{i['addr']:x} {{")
        w("\t\t\t\tcompatible = \"xlnx,axi-iic-2.1\", \"xlnx,xps-iic-2.00.a\";")
        w(f"\t\t\t\treg = {self.reg(i['addr'], i['size'])};")
        if i.get("f2p") is not None:
            self.irq_lines(w, "\t\t\t\t", i["f2p"])
        w("\t\t\t\tclocks = <&camhead_pl_clk>;")
        w(f"\t\t\t\tclock-frequency = <{self.i2c_clock}>;")
        w("\t\t\t\t#address-cells = <1>;")
        w("\t\t\t\t#size-cells = <0>;")
        for mux in self.muxes:
            addr = num(mux["address"], "mux.address")
            reset = mux.get("reset_gpio")
            w("")
            w(f"\t\t\t\t// {mux['name']}: described for completeness but disabled: camheadd drives the")
            w("\t\t\t\t// switch and its reset line itself through /dev/i2c-N (board.json), so no")
            w("\t\t\t\t// kernel i2c-mux driver may own it.")
            w(f"\t\t\t\ti2c-mux@{addr:x} {{")
            w(f"\t\t\t\t\tcompatible = \"nxp,{mux['part'].replace('pca9548a', 'pca9548')}\";")
            w(f"\t\t\t\t\treg = <0x{addr:x}>;")
            w("\t\t\t\t\t#address-cells = <1>;")
            w("\t\t\t\t\t#size-cells = <0>;")
            if reset in self.lines:
                w(f"\t\t\t\t\treset-gpios = <&camhead_gpio {self.lines.index(reset)} 1>; // {reset}, active low")
            w("\t\t\t\t\tstatus = \"disabled\";")
            channels = sorted({s["channel"] for s in self.sensors if s.get("mux") == mux["name"]})
            for ch in channels:
                w("")
                w(f"\t\t\t\t\ti2c@{ch} {{")
                w(f"\t\t\t\t\t\treg = <{ch}>;")
                w("\t\t\t\t\t\t#address-cells = <1>;")
                w("\t\t\t\t\t\t#size-cells = <0>;")
                for s in self.sensors:
                    if s.get("mux") == mux["name"] and s["channel"] == ch:
                        a = num(s["address"], "sensor.address")
                        w(f"\t\t\t\t\t\tcamera@{a:x} {{ // slot {s['slot']}, {s.get('receiver', '')}")
                        w(f"\t\t\t\t\t\t\tcompatible = \"sony,{s['part']}\";")
                        w(f"\t\t\t\t\t\t\treg = <0x{a:x}>;")
                        w("\t\t\t\t\t\t\tstatus = \"disabled\";")
                        w("\t\t\t\t\t\t};")
                w("\t\t\t\t\t};")
            w("\t\t\t\t};")
        w("\t\t\t};")

    def render_dma(self, w):
        c = self.addr_cells
        w("\tfragment@2 {")
        w("\t\ttarget-path = \"/\";")
        w("\t\t__overlay__ {")
        w(f"\t\t\t#address-cells = <{c}>; // as in the base tree's root")
        w(f"\t\t\t#size-cells = <{c}>;")
        w("\t\t\t// DMA memory for the PL: " + "; ".join(
            f"{label} {n} x {b:,} B" for label, n, b in self.dma_parts) + ".")
        w("\t\t\t// Reserved memory takes effect only when the overlay is merged before the kernel")
        w("\t\t\t// starts (U-Boot \"fdt apply\" or fdtoverlay), which is how camhead boots.")
        w("\t\t\treserved-memory {")
        w(f"\t\t\t\t#address-cells = <{c}>;")
        w(f"\t\t\t\t#size-cells = <{c}>;")
        w("\t\t\t\tranges;")
        w("")
        w("\t\t\t\tcamhead_dma: camhead-dma {")
        w("\t\t\t\t\tcompatible = \"shared-dma-pool\";")
        w("\t\t\t\t\treusable;")
        w(f"\t\t\t\t\tsize = <{cells(self.dma_size, c)}>; // {self.dma_size // MiB} MiB")
        w(f"\t\t\t\t\talignment = <{cells(MiB, c)}>;")
        w("\t\t\t\t};")
        w("\t\t\t};")
        w("")
        w(f"\t\t\t{self.udmabuf} {{")
        w("\t\t\t\tcompatible = \"ikwzm,u-dma-buf\";")
        w(f"\t\t\t\tdevice-name = \"{self.udmabuf}\";")
        w(f"\t\t\t\tsize = <0x{self.dma_size:x}>;")
        w("\t\t\t\tmemory-region = <&camhead_dma>;")
        w("\t\t\t\tdma-coherent;" if self.soc == "zynqmp" else "\t\t\t\tsync-mode = <1>;")
        w("\t\t\t};")
        w("\t\t};")
        w("\t};")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", required=True, help="fpga-bitstreams/<design> folder")
    ap.add_argument("--board", required=True, help="bsp/<board> folder")
    ap.add_argument("--root", help="paths in the header are relative to this folder")
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--out", help="write the overlay here")
    group.add_argument("--check", help="exit 1 when this file is not what would be generated")
    args = ap.parse_args(argv)
    design, board = Path(args.design), Path(args.board)
    target = Path(args.out or args.check).resolve()
    if args.root:
        root = Path(args.root).resolve()
        design, board = design.resolve().relative_to(root), board.resolve().relative_to(root)
        import os
        os.chdir(root)
    try:
        text = Overlay(design, board).render()
    except (GenError, KeyError, TypeError) as e:
        print(f"gen_overlay: error: {e}", file=sys.stderr)
        return 1
    if args.check:
        current = target.read_text() if target.exists() else ""
        if current != text:
            print(f"gen_overlay: {args.check} is stale: regenerate with "
                  f"tools/flash/gen_overlay.py --root . --design {design} --board {board} "
                  f"--out {args.check}", file=sys.stderr)
            return 1
        return 0
    out = target
    if not out.exists() or out.read_text() != text:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
