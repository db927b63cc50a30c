"""The matplotlib wireframe replay (the fallback when EGL rendering is unavailable) and the
forward kinematics the replay's plots share.

:class:`Kinematics` is a Drake plant of the logged robot built from the same MJCF (no
simulation): it places the robot's collision primitives by FK of a logged q and gives the
racket's speed from q, v. :func:`render_animation` draws those primitives (capsules/cylinders as
thick segments, spheres as dots, boxes as wireframes), the racket's string bed, the shuttle and
its trail, the predicted crossing, the net and the court lines from two views into a GIF.
"""

from __future__ import annotations

import numpy as np

from hb_drake.diagrams.rally_log import RallyLogError

_TRAIL_S = 0.6
_EMPTY = np.zeros(0)  # (matplotlib's 3-D lines need arrays, not lists, to mask NaN)


class Kinematics:
    """A Drake plant of the logged robot for FK (no simulation): primitives and racket."""

    def __init__(self, q_names, config=None):
        from pydrake.geometry import Box, Capsule, Cylinder, Role, Sphere
        from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
        from pydrake.systems.framework import DiagramBuilder

        from hb_drake.config import load_config
        from hb_drake.models.drake_plant import add_g1_racket

        cfg = config if config is not None else load_config()
        builder = DiagramBuilder()
        plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=cfg.sim.time_step_s),
                                      builder)  # fmt: skip
        self.handles = add_g1_racket(plant, sg, cfg)
        plant.Finalize()
        self.plant = plant
        self.ctx = plant.CreateDefaultContext()
        inst = self.handles.model_instance
        names = plant.GetPositionNames(inst, add_model_instance_prefix=False)
        missing = [n for n in q_names if n not in names]
        if missing:
            raise RallyLogError(f"log q_names not in the model: {missing[:5]}")
        local = plant.GetPositionsFromArray(inst, np.arange(plant.num_positions(), dtype=float))
        self.q_cols = np.array([int(local[names.index(n)]) for n in q_names])
        vnames = plant.GetVelocityNames(inst, add_model_instance_prefix=False)
        vlocal = plant.GetVelocitiesFromArray(inst, np.arange(plant.num_velocities(), dtype=float))
        robot_v = [i for i, n in enumerate(vnames) if not n.startswith("shuttle")]
        self.v_cols = np.array([int(vlocal[i]) for i in robot_v])
        self.q0 = plant.GetPositions(self.ctx).copy()
        # Robot + racket collision primitives, in their body frames.
        insp = sg.model_inspector()
        skip = {self.handles.shuttle.index()}
        self.segments, self.spheres, self.boxes, self.rings = [], [], [], []
        for gid in insp.GetAllGeometryIds(Role.kProximity):
            body = plant.GetBodyFromFrameId(insp.GetFrameId(gid))
            if body is None or body.index() in skip or body.model_instance() != inst:
                continue
            shape = insp.GetShape(gid)
            X_BG = insp.GetPoseInFrame(gid)
            R, p = X_BG.rotation().matrix(), X_BG.translation()
            if isinstance(shape, (Capsule, Cylinder)):
                r, L = shape.radius(), shape.length()
                if isinstance(shape, Cylinder) and L < r:  # a flat disc: the string bed
                    ang = np.linspace(0, 2 * np.pi, 17)
                    ring = np.stack([r * np.cos(ang), r * np.sin(ang), 0 * ang], 1)
                    self.rings.append((body, (R @ ring.T).T + p))
                else:
                    ends = np.array([p - R[:, 2] * L / 2, p + R[:, 2] * L / 2])
                    self.segments.append((body, ends, r))
            elif isinstance(shape, Sphere):
                self.spheres.append((body, p, shape.radius()))
            elif isinstance(shape, Box):
                h = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
                corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1)
                                    for sz in (-1, 1)]) * h  # fmt: skip
                self.boxes.append((body, (R @ corners.T).T + p))
        self.court = cfg.court

    def set_q(self, q: np.ndarray) -> None:
        q_full = self.q0.copy()
        q_full[self.q_cols] = q
        self.plant.SetPositions(self.ctx, q_full)

    def racket_speed(self, q: np.ndarray, v: np.ndarray) -> float:
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            return float("nan")  # a series lost to a truncated file
        self.set_q(q)
        v_full = np.zeros(self.plant.num_velocities())
        v_full[self.v_cols] = v
        self.plant.SetVelocities(self.ctx, v_full)
        V = self.plant.EvalBodySpatialVelocityInWorld(self.ctx, self.handles.racket)
        return float(np.linalg.norm(V.translational()))

    def primitives_W(self, q: np.ndarray):
        """(segments (n,2,3), widths (n,), sphere centres (m,3), box edges, rings) in W."""
        self.set_q(q)
        pose = {}

        def X(body):
            if body.index() not in pose:
                Xb = self.plant.EvalBodyPoseInWorld(self.ctx, body)
                pose[body.index()] = (Xb.rotation().matrix(), Xb.translation())
            return pose[body.index()]

        segs, widths = [], []
        for body, ends, r in self.segments:
            R, p = X(body)
            segs.append((R @ ends.T).T + p)
            widths.append(r)
        edges = []
        for body, corners in self.boxes:
            R, p = X(body)
            c = (R @ corners.T).T + p
            for i in range(8):
                for j in range(i + 1, 8):
                    if bin(i ^ j).count("1") == 1:
                        edges.append(np.array([c[i], c[j]]))
        spheres = np.array([X(b)[0] @ c + X(b)[1] for b, c, _ in self.spheres]).reshape(-1, 3)
        rings = [(X(b)[0] @ pts.T).T + X(b)[1] for b, pts in self.rings]
        return np.array(segs).reshape(-1, 2, 3), np.array(widths), spheres, edges, rings


def _frame_indices(t: np.ndarray, fps: float, max_frames: int) -> np.ndarray:
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    span = t[-1] - t[0]
    n = int(min(max_frames, max(1, np.floor(span * fps) + 1)))
    times = t[0] + np.arange(n) * (span / max(n - 1, 1))
    return np.unique(np.clip(np.searchsorted(t, times), 0, len(t) - 1))


def _court_lines(ax, court, clip: bool = False) -> None:
    """Singles lines of both halves and the net outline (densely sampled so that a clipped
    close-up view still shows the parts inside its limits)."""
    x0, x1, y0, y1 = court.landing_region_C()

    def poly(xs, ys, zs, **kw):
        pts = np.array([xs, ys, zs], dtype=float).T
        dense = np.concatenate([np.linspace(a, b, 40, endpoint=False) for a, b in
                                zip(pts[:-1], pts[1:])] + [pts[-1:]])  # fmt: skip
        ax.plot(*dense.T, axlim_clip=clip, **kw)

    for xa, xb in ((x0, x1), (-x1, -x0)):
        poly([xa, xb, xb, xa, xa], [y0, y0, y1, y1, y0], [0] * 5, color="0.6", lw=0.8)
    w, zt, zb = court.net_half_width_m, court.net_height_m, court.net_bottom_m
    poly([0, 0, 0, 0, 0], [-w, w, w, -w, -w], [zb, zb, zt, zt, zb], color="0.3", lw=1.0)


def render_animation(log: dict, path: Path, kin: Kinematics, *, fps: float,
                     max_frames: int) -> int:  # fmt: skip
    """Write the 3-D animation as a GIF; returns the number of frames.

    The static scene (axes, court, net) is drawn once and the moving artists are blitted over
    it each frame (matplotlib's blitting, with the 3-D projection fixed after the first draw),
    so a frame costs a few milliseconds; frames go straight to Pillow's GIF writer.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Line3DCollection
    from PIL import Image

    t = log["t"]
    idx = _frame_indices(t, fps, max_frames)
    names = log["q_names"].tolist()
    base_xy = log["q"][0, [names.index("pelvis_x"), names.index("pelvis_y")]]
    fig = plt.figure(figsize=(10.0, 4.6), dpi=72)
    views = [  # (limits, box aspect, zoom, view): the court, and a close-up around the robot
        (((-4.5, 5.0), (-3.0, 3.0), (0.0, 3.0)), (9.5, 6.0, 3.0), 1.25, (18, -60)),
        (((base_xy[0] - 1.0, base_xy[0] + 1.4), (base_xy[1] - 1.2, base_xy[1] + 1.2), (0.0, 2.4)),
         (2.4, 2.4, 2.4), 1.0, (12, -35)),
    ]  # fmt: skip
    segs0, widths, _, edges0, _ = kin.primitives_W(log["q"][idx[0]])
    panels = []
    for k, (lims, aspect, zoom, (elev, azim)) in enumerate(views):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        ax.set_xlim(*lims[0]), ax.set_ylim(*lims[1]), ax.set_zlim(*lims[2])
        ax.set_box_aspect(aspect, zoom=zoom)
        ax.set_xlabel("x (m)"), ax.set_ylabel("y (m)"), ax.set_zlabel("z (m)")
        ax.view_init(elev=elev, azim=azim)
        clip = k == 1  # the close-up hides what lies outside its limits
        _court_lines(ax, kin.court, clip)
        scale = 160 if k == 0 else 420  # capsule radius (m) -> line width (pt) in each view
        art = {"body": Line3DCollection(segs0, linewidths=np.clip(widths * scale, 1.0, 14.0),
                                        colors="tab:blue"),
               "boxes": Line3DCollection(edges0 or [np.zeros((2, 3))], linewidths=0.8,
                                         colors="tab:blue")}  # fmt: skip
        ax.add_collection3d(art["body"], autolim=False)
        ax.add_collection3d(art["boxes"], autolim=False)
        (art["spheres"],) = ax.plot([], [], [], "o", color="tab:blue", ms=3 if k == 0 else 6)
        (art["ring"],) = ax.plot([], [], [], "-", color="tab:red", lw=1.5 if k == 0 else 2.5)
        (art["shuttle"],) = ax.plot([], [], [], "o", color="k", ms=4 if k == 0 else 6,
                                   axlim_clip=clip)
        (art["trail"],) = ax.plot([], [], [], "-", color="0.2", lw=0.8, axlim_clip=clip)
        (art["cross"],) = ax.plot([], [], [], "x", color="tab:green", ms=7, mew=2,
                                 axlim_clip=clip)
        for a in art.values():
            a.set_animated(True)
        panels.append((ax, art))
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.93, wspace=0.0)
    title = fig.text(0.5, 0.96, "", ha="center", va="center", fontsize=11)
    title.set_animated(True)
    fig.canvas.draw()  # the static scene; fixes each ax.M, the projection the blits use
    background = fig.canvas.copy_from_bbox(fig.bbox)
    serve_t, outcome = log["serve_t"], log["outcome"]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    trail_n = max(1, int(_TRAIL_S / max(dt, 1e-6)))
    frames = []
    for i in idx:
        segs, _, spheres, edges, rings = kin.primitives_W(log["q"][i])
        p = log["shuttle_p"][i]
        lo = max(0, i - trail_n)
        s = int(np.searchsorted(serve_t, t[i], side="right")) - 1
        if s >= 0:  # the trail never reaches back before the current serve's launch
            lo = max(lo, int(np.searchsorted(t, serve_t[s])))
        tr = log["shuttle_p"][lo:i + 1]
        c = log["pred_cross_p"][i] if log["pred_valid"][i] > 0.5 else None
        fig.canvas.restore_region(background)
        for ax, art in panels:
            art["body"].set_segments(segs)
            art["boxes"].set_segments(edges or [np.zeros((2, 3))])
            art["spheres"].set_data_3d(*spheres.T)
            if rings:
                art["ring"].set_data_3d(*rings[0].T)
            art["shuttle"].set_data_3d(*(np.array([x]) for x in p))
            art["trail"].set_data_3d(tr[:, 0], tr[:, 1], tr[:, 2])
            if c is not None:
                art["cross"].set_data_3d(*(np.array([x]) for x in c))
            else:
                art["cross"].set_data_3d(_EMPTY, _EMPTY, _EMPTY)
            for a in art.values():
                if hasattr(a, "do_3d_projection"):
                    a.do_3d_projection()
                ax.draw_artist(a)
        label = f"serve {s + 1}: {outcome[s]}" if s >= 0 else "before the first serve"
        title.set_text(f"t = {t[i]:5.2f} s   {label}")
        fig.draw_artist(title)
        frames.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()))
    plt.close(fig)
    span = t[idx[-1]] - t[idx[0]] if len(idx) > 1 else 1.0
    duration_ms = max(20, int(round(1000.0 * span / max(len(idx) - 1, 1))))
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=duration_ms, loop=0,
                   optimize=False)  # fmt: skip
    return len(idx)
