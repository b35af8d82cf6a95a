"""The gait itself: an animated side and front view of the robot walking (GIF or self-contained HTML).

The episode is simulated once with records at the control rate; each frame then poses a kinematic
copy of the model from the recorded joint angles, torso roll and pitch and centre of mass, and draws
every collision box projected on the sagittal (x-z) and frontal (y-z) planes with the ground profile.
The torso's yaw is not recorded and is drawn as 0 (heading changes of a few degrees do not show).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["replay", "ReplayError"]


class ReplayError(ValueError):
    """The animation cannot be written as asked; the message says why."""


def _boxes(skeleton):
    """(body node, local transform 4x4, half sizes) of every collision box."""
    import dartpy as dart

    boxes = []
    for b in range(skeleton.getNumBodyNodes()):
        body = skeleton.getBodyNode(b)
        for s in range(body.getNumShapeNodes()):
            node = body.getShapeNode(s)
            shape = node.getShape()
            if node.getCollisionAspect() is None or not isinstance(shape, dart.dynamics.BoxShape):
                continue
            boxes.append((body, node.getRelativeTransform().matrix(), np.asarray(shape.getSize()) / 2))
    return boxes


_CORNERS = np.array([[sx, sy, sz, 1.0] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points (monotone chain), for drawing a projected box."""
    pts = sorted(map(tuple, points))
    if len(pts) <= 2:
        return np.array(pts)

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1]) - (
                    out[-1][1] - out[-2][1]) * (p[0] - out[-2][0]) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def _pose_frames(result, config, fps: float):
    """World corners (frames, boxes, 8, 3) of the recorded episode, and the frame times."""
    import dartpy as dart

    from symgait.robot import JOINT_NAMES
    from symgait.sim import load_robot, place_robot, terrain_of

    ts = result.timeseries
    model = load_robot()
    sk = model.skeleton
    terrain = terrain_of(config)
    q_cols = [f"q_{j}" for j in JOINT_NAMES]
    place_robot(model, terrain, ts[q_cols].iloc[0].to_numpy())  # where the episode placed it
    start_com = np.asarray(sk.getCOM()) - np.array([ts["com_x"].iloc[0], ts["com_y"].iloc[0], 0.0])
    boxes = _boxes(sk)
    step = max(1, int(round(1.0 / (fps * (ts["t"].iloc[1] - ts["t"].iloc[0]))))) if len(ts) > 1 else 1
    frames, times = [], []
    for i in range(0, len(ts), step):
        row = ts.iloc[i]
        q = sk.getPositions()
        q[model.dof_of_joint] = row[q_cols].to_numpy(dtype=float)
        iso = dart.math.Isometry3()
        iso.set_rotation(dart.math.eulerZYXToMatrix([0.0, float(row["pitch"]), float(row["roll"])]))
        iso.set_translation([0.0, 0.0, 0.0])
        q[:6] = dart.dynamics.FreeJoint.convertToPositions(iso)
        sk.setPositions(q)
        x = start_com[0] + float(row["com_x"])
        target = np.array([x, start_com[1] + float(row["com_y"]), float(row["com_z"]) + float(terrain.height(x))])
        q[3:6] += target - np.asarray(sk.getCOM())
        sk.setPositions(q)
        corners = [(body.getWorldTransform().matrix() @ local @ (_CORNERS * np.append(half, 1.0)).T).T[:, :3]
                   for body, local, half in boxes]
        frames.append(np.array(corners))
        times.append(float(row["t"]))
    return np.array(frames), np.array(times), terrain


def replay(controller, config, duration: float, out: Path, *, fps: float = 20.0, title: str = "") -> Path:
    """Simulate ``controller`` on ``config`` for ``duration`` s and write the animation to ``out``.

    ``out`` ending in ``.gif`` gives an animated GIF, ``.html`` a self-contained page (JavaScript player).
    """
    out = Path(out)
    if out.suffix.lower() not in (".gif", ".html"):
        raise ReplayError(f"--out must end in .gif or .html, got {out.name!r}")
    if not (0 < fps <= 60):
        raise ReplayError(f"fps must be in (0, 60], got {fps}")
    from symgait.sim import run_episode

    result = run_episode(controller, config, duration)
    if result.timeseries is None or len(result.timeseries) < 2:
        raise ReplayError("the episode recorded no motion to replay")
    frames, times, terrain = _pose_frames(result, config, fps)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.collections import PolyCollection

    fig, (side, front) = plt.subplots(1, 2, figsize=(9, 4.2), gridspec_kw={"width_ratios": [1.6, 1]})
    views = ((side, (0, 2), "side view (x forward)", "x (m)"), (front, (1, 2), "front view (y left)", "y (m)"))
    collections = []
    for ax, _, name, xlabel in views:
        ax.set_title(name, fontsize=9)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("z (m)")
        ax.set_aspect("equal")
        coll = PolyCollection([], facecolors="#4c72b0", edgecolors="#1b2a49", linewidths=0.5, alpha=0.85)
        ax.add_collection(coll)
        collections.append(coll)
    label = fig.suptitle("", fontsize=10)
    ground_x = np.linspace(frames[..., 0].min() - 0.3, frames[..., 0].max() + 0.3, 200)
    side.plot(ground_x, terrain.height(ground_x), color="#6b4f2a", lw=2)
    floor = front.axhline(0.0, color="#6b4f2a", lw=2)

    def draw(k):
        corners = frames[k]
        for coll, (_, axes, _, _) in zip(collections, views):
            coll.set_verts([_hull(c[:, list(axes)]) for c in corners])
        cx, cy = corners[..., 0].mean(), corners[..., 1].mean()
        z0 = float(terrain.height(cx))
        side.set_xlim(cx - 0.3, cx + 0.3)
        side.set_ylim(z0 - 0.05, z0 + 0.5)
        front.set_xlim(cy - 0.25, cy + 0.25)
        front.set_ylim(z0 - 0.05, z0 + 0.5)
        floor.set_ydata([z0, z0])
        label.set_text(f"{title}  t = {times[k]:.2f} s")
        return collections

    anim = FuncAnimation(fig, draw, frames=len(frames), interval=1000.0 / fps, blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix.lower() == ".gif":
        anim.save(out, writer=PillowWriter(fps=fps))
    else:
        out.write_text(anim.to_jshtml(fps=fps, default_mode="loop"), encoding="utf-8")
    plt.close(fig)
    return out
