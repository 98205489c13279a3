"""One lockstep episode for the repeatability test, run as a script: the room mapped, the base docked,
a moved cube restored; prints the world afterwards as JSON (true poses, joints, robot time)."""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "skills" / "motion"))   # motion_stage
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "skills"))              # skill_runs

from motion_stage import dock, run, work_on, world  # noqa: E402
from skills.robots.sim import lockstep  # noqa: E402


def main(timing: str) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        services = lockstep({"seed": 0, "state": "mess", "knowledge": str(Path(tmp) / "site.db"), "timing": timing})
        try:
            dock(services)
            services.sim.move("blue_block", at=(-0.30, -0.28), yaw=-0.5, table="table")
            outcome, _, _ = run(services, "  restore_object\n", blackboard=work_on(services, "blue_block", 0))
            w = world(services)
            return {"outcome": outcome.result,
                    "base": [float(v) for v in w.base.pose],
                    "joints": {k: float(v) for k, v in sorted(w.joint_positions().items())},
                    "objects": {o.name: [float(v) for v in o.table_pose] for o in w.ground_truth().objects
                                if o.table_pose is not None},
                    "motion_time": services.clock.motion_time()}
        finally:
            services.close()


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1] if len(sys.argv) > 1 else "repeatable")))
