"""Does a pin go in from slightly off centre, as a real fit does? The oracle aimed beside the
hole by a fraction of the clearance and by more than it, on the tight tasks.

    PYTHONPATH=. python bench/offcentre.py [--trials 10] [--tasks aux,usb_c,...] [--chamfer-mm 0,task]
                                           [--out docs/results/offcentre.md]

Prints (and with --out writes as Markdown, headed by this command) one row per task and
chamfer: the oracle's insertions out of `--trials` at each offset (mm, along the socket's x),
with the clearance and the chamfer beside it. `--chamfer-mm` lists the chamfers to build each
task with: a number (mm) or `task` for the task file's own. An offset under the clearance
should insert every time; past it only an entry chamfer can guide the pin in, up to about the
clearance plus the chamfer's width.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from rich.console import Console
from rich.table import Table

from insertionctl.policy.oracle import run_oracle
from insertionctl.sim.cell import SimCell
from insertionctl.spec import load_task, resolve_task

TIGHT = "aux,usb_c,hdmi,rj45,key,dc12v,usb,vga"
OFFSETS_MM = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--tasks", default=TIGHT)
    ap.add_argument("--chamfer-mm", default="task", help="comma-separated: numbers (mm) or 'task'")
    ap.add_argument("--out", type=Path, help="also write the table here as Markdown")
    args = ap.parse_args()
    rows = []
    table = Table(title=f"oracle from off centre: inserted of {args.trials}, grasp noise on")
    table.add_column("task")
    table.add_column("clearance (mm)")
    table.add_column("chamfer (mm)")
    for mm in OFFSETS_MM:
        table.add_column(f"{mm:g} mm off")
    for name in args.tasks.split(","):
        for chamfer in args.chamfer_mm.split(","):
            spec = load_task(resolve_task(name))
            if chamfer != "task":
                spec = dataclasses.replace(spec, socket=dataclasses.replace(spec.socket, chamfer=float(chamfer) * 1e-3))
            row = [name, f"{spec.plug.clearance * 1e3:.2f}", f"{spec.socket.chamfer * 1e3:.2f}"]
            with SimCell(spec, cameras=False) as cell:
                for mm in OFFSETS_MM:
                    results = run_oracle(cell, trials=args.trials, seed=5, lateral_offset=mm * 1e-3)
                    row.append(str(sum(r.success for r in results)))
            table.add_row(*row)
            rows.append(row)
    Console().print(table)
    if args.out:
        head = ["task", "clearance (mm)", "chamfer (mm)"] + [f"{mm:g} mm off" for mm in OFFSETS_MM]
        lines = [f"Regenerate: `PYTHONPATH=. python {' '.join(['bench/offcentre.py', *sys.argv[1:]])}`", "",
                 f"Oracle aimed beside the hole along the socket's x, inserted of {args.trials} trials (grasp noise on):", "",
                 "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
