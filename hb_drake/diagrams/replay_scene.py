"""The scene the rendered replay draws: the project's G1 + racket + court plant, coloured, plus
render-only markers (the shuttle drawn large enough to read, its trail, the predicted crossing,
the court lines), and the two cameras.

Nothing here simulates: :class:`ReplayScene` poses the plant from one logged sample at a time and
Drake's ``RenderEngineVtk`` renders it. The markers are free bodies of their own model instance
with illustration/perception geometry only (no proximity role), so the robot's model instance
and the logged ``q`` columns map exactly as in the runtime.

Colours: the robot table's ``visual`` section (visual-only; the MJCF both engines load does not
carry it); court colours are chosen here.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import yaml

# Render-only sizes (m): the 14 mm shuttle would be ~2 px wide in the court view, so it is drawn
# as a 30 mm sphere; trail dots shrink with age.
SHUTTLE_DRAW_RADIUS_M = 0.030
TRAIL_RADIUS_RANGE_M = (0.016, 0.006)
CROSSING_DISC_RADIUS_M = 0.09
LINE_WIDTH_M = 0.04  # BWF Law 1: court lines are 40 mm wide
_HIDDEN_P_W = np.array([0.0, 0.0, -100.0])  # where unused markers wait, under the floor

COURT_RGBA = {
    "floor": (0.13, 0.40, 0.30, 1.0),  # court green
    "net": (0.08, 0.08, 0.08, 0.55),
    "line": (0.95, 0.95, 0.95, 1.0),
    "shuttle": (1.00, 0.92, 0.20, 1.0),
    "trail": (1.00, 0.85, 0.30, 0.75),
    "crossing": (0.15, 0.85, 0.35, 0.65),
}


def renderer_params(backend: str = "EGL", shadows: bool = False):
    """RenderEngineVtk settings of the replay: an overhead sun (world frame) and a weaker
    camera headlight so the floor and the court lines are lit at the court view's grazing angle,
    a dark hall behind the bright shuttle; optional shadow mapping (about 2x the render cost)."""
    from pydrake.geometry import LightParameter, RenderEngineVtkParams

    lights = [LightParameter(type="directional", frame="world", direction=[0.35, 0.25, -1.0],
                             intensity=0.9),
              LightParameter(type="directional", frame="camera", direction=[0.0, 0.0, 1.0],
                             intensity=0.45)]  # fmt: skip
    return RenderEngineVtkParams(backend=backend, lights=lights, cast_shadows=shadows,
                                 shadow_map_size=512, default_clear_color=[0.16, 0.19, 0.25])


def robot_colours(table_path=None) -> tuple[tuple, list[tuple[re.Pattern, tuple]], dict]:
    """(default rgba, [(body-name pattern, rgba)], {racket geom name: rgba}) from the robot
    table's ``visual`` section; refuses a malformed section with the table's path."""
    from hb_drake.models.robot_table import TABLE_PATH

    path = table_path or TABLE_PATH
    raw = (yaml.safe_load(open(path, encoding="utf-8").read()) or {}).get("visual")
    if raw is None:
        raise ValueError(f"{path}: no 'visual' section")

    def rgba(x, where):
        v = tuple(float(c) for c in x)
        if len(v) != 4 or not all(0.0 <= c <= 1.0 for c in v):
            raise ValueError(f"{path}: visual {where}: rgba needs 4 numbers in [0, 1], got {x}")
        return v

    links = [(re.compile(e["match"]), rgba(e["rgba"], e["match"])) for e in raw.get("links", [])]
    racket = {k: rgba(v, k) for k, v in raw.get("racket", {}).items()}
    return rgba(raw["default_rgba"], "default_rgba"), links, racket


def look_at(eye_W, target_W, up_W=(0.0, 0.0, 1.0)):
    """X_WC of a Drake camera at ``eye_W`` looking at ``target_W`` (camera +z forward, +x right,
    +y down in the image)."""
    from pydrake.math import RigidTransform, RotationMatrix

    eye, target = np.asarray(eye_W, float), np.asarray(target_W, float)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up_W, float))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("camera looks along its up vector")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), eye)


@dataclass(frozen=True)
class CameraView:
    """A camera: image size (px), vertical field of view (rad), eye and target in C (m);
    ``follow`` views are placed relative to the pelvis position (x, y) of the frame."""

    name: str
    width: int
    height: int
    fov_y_rad: float
    eye_m: tuple[float, float, float]
    target_m: tuple[float, float, float]
    follow: bool = False


NET_SIDE_MARGIN_M = 0.3


def view_pose(view: CameraView, base_xy_m=(0.0, 0.0)):
    """X_WC of ``view`` for a robot whose pelvis is at ``base_xy_m``: a follow view keeps its
    offset from the pelvis but stays ``NET_SIDE_MARGIN_M`` on the robot's side of the net (the
    net mesh between camera and robot would dim the picture)."""
    eye, target = np.array(view.eye_m, float), np.array(view.target_m, float)
    if view.follow:
        off = np.array([base_xy_m[0], base_xy_m[1], 0.0])
        eye, target = eye + off, target + off
        eye[0] = min(eye[0], -NET_SIDE_MARGIN_M)
    return look_at(eye, target)


def default_views(scale: float = 1.0) -> tuple[CameraView, CameraView]:
    """The court view (behind and beside the robot's half, both halves in the frame) and a
    close-up of the robot from its front-right (the racket side); image sizes are rounded to
    multiples of 16 (what H.264's macroblocks want)."""
    def px(n):  # a multiple of 16 (H.264 macroblocks), at least 16
        return max(16, int(round(n * scale / 16.0)) * 16)

    w, h, s = px(960), px(544), px(544)
    return (CameraView("court", w, h, np.deg2rad(40.0), (-7.0, -4.2, 2.8), (0.6, 0.0, 0.9)),
            CameraView("robot", s, s, np.deg2rad(44.0), (1.7, -2.5, 1.55), (0.25, -0.15, 0.98),
                       follow=True))  # fmt: skip


class ReplayScene:
    """The plant of the logged robot, markers and a renderer, posed one sample at a time."""

    def __init__(self, config, q_names, trail_samples: int, params=None):
        from pydrake.geometry import (
            Box, Cylinder, MakeRenderEngineVtk, PerceptionProperties, RenderLabel, Rgba, Role,
            RoleAssign, Sphere,
        )  # fmt: skip
        from pydrake.math import RigidTransform, RotationMatrix
        from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
        from pydrake.multibody.tree import SpatialInertia
        from pydrake.systems.framework import DiagramBuilder

        from hb_drake.diagrams.rally_log import RallyLogError
        from hb_drake.models.drake_plant import add_g1_racket

        self._RigidTransform = RigidTransform
        builder = DiagramBuilder()
        plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=config.sim.time_step_s),
                                      builder)  # fmt: skip
        self.handles = add_g1_racket(plant, sg, config)
        inst = self.handles.model_instance
        markers = plant.AddModelInstance("replay_markers")
        inertia = SpatialInertia.SolidSphereWithMass(1e-3, 0.01)

        def marker(name, shape, rgba, X=RigidTransform()):
            body = plant.AddRigidBody(name, markers, inertia)
            plant.RegisterVisualGeometry(body, X, shape, name, np.array(rgba, float))
            return body

        self.shuttle_marker = marker("shuttle_marker", Sphere(SHUTTLE_DRAW_RADIUS_M),
                                     COURT_RGBA["shuttle"])  # fmt: skip
        radii = np.linspace(*TRAIL_RADIUS_RANGE_M, max(trail_samples, 1))
        self.trail = [marker(f"trail_{i}", Sphere(r), COURT_RGBA["trail"])
                      for i, r in enumerate(radii)]  # fmt: skip
        # The crossing plane is x = const: a thin disc with its axis along x.
        self.crossing_marker = marker(
            "crossing_marker", Cylinder(CROSSING_DISC_RADIUS_M, 0.01), COURT_RGBA["crossing"],
            RigidTransform(RotationMatrix.MakeYRotation(np.pi / 2), [0.0, 0.0, 0.0]))
        world = plant.world_body()
        own = set()  # the lines keep the colour they are registered with
        for k, (p, size) in enumerate(court_line_boxes(config.court)):
            own.add(f"court_line_{k}")
            plant.RegisterVisualGeometry(world, RigidTransform(p), Box(*size), f"court_line_{k}",
                                         np.array(COURT_RGBA["line"], float))  # fmt: skip
        plant.Finalize()
        # Colours of the parsed geometries (their perception role: what the renderer draws).
        default, links, racket = robot_colours()
        insp = sg.model_inspector()
        for gid in insp.GetAllGeometryIds(Role.kPerception):
            body = plant.GetBodyFromFrameId(insp.GetFrameId(gid))
            if body is None or body.model_instance() not in (inst, world.model_instance()):
                continue
            name = insp.GetName(gid).split("::")[-1]
            if name in own:
                continue
            if body.name() == "world" or name in ("floor", "net"):
                rgba = COURT_RGBA["floor" if name == "floor" else "net"]
            elif body.index() == self.handles.shuttle.index():
                rgba = COURT_RGBA["shuttle"]
            elif name in racket:
                rgba = racket[name]
            else:
                rgba = next((c for pat, c in links if pat.fullmatch(body.name())), default)
            src = plant.get_source_id()
            # Perception properties cannot be replaced in place: remove, then assign anew.
            perception = PerceptionProperties()
            perception.AddProperty("phong", "diffuse", Rgba(*rgba))
            perception.AddProperty("label", "id", RenderLabel(int(body.index())))
            sg.RemoveRole(src, gid, Role.kPerception)
            sg.AssignRole(src, gid, perception, RoleAssign.kNew)
        params = params if params is not None else renderer_params()
        sg.AddRenderer("vtk", MakeRenderEngineVtk(params))
        self.diagram = builder.Build()
        self.plant, self.scene_graph = plant, sg
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.sg_context = sg.GetMyContextFromRoot(self.context)
        names = plant.GetPositionNames(inst, add_model_instance_prefix=False)
        missing = [n for n in q_names if n not in names]
        if missing:
            raise RallyLogError(f"log q_names not in the model: {missing[:5]}")
        local = plant.GetPositionsFromArray(inst, np.arange(plant.num_positions(), dtype=float))
        self.q_cols = np.array([int(local[names.index(n)]) for n in q_names])
        self._q = plant.GetPositions(self.plant_context).copy()
        self._world_frame = sg.model_inspector().world_frame_id()
        self._cameras = {}

    def _place(self, body, p_W) -> None:
        p = _HIDDEN_P_W if p_W is None or not np.all(np.isfinite(p_W)) else np.asarray(p_W)
        self.plant.SetFreeBodyPose(self.plant_context, body, self._RigidTransform(p))

    def set_sample(self, q_robot, p_shuttle_W, trail_W, crossing_W) -> None:
        """Pose the scene: the robot's logged q (a non-finite row keeps the previous pose, as a
        truncated log leaves lost rows), the shuttle, the trail (newest first; fewer points than
        dots hide the rest) and the predicted crossing (None: hidden)."""
        if np.all(np.isfinite(q_robot)):
            self._q[self.q_cols] = q_robot
        # Every marker is placed after this, so their entries of _q need not be current.
        self.plant.SetPositions(self.plant_context, self._q)
        self._place(self.handles.shuttle, p_shuttle_W)
        self._place(self.shuttle_marker, p_shuttle_W)
        trail_W = np.asarray(trail_W, float).reshape(-1, 3)
        for i, body in enumerate(self.trail):
            self._place(body, trail_W[i] if i < len(trail_W) else None)
        self._place(self.crossing_marker, crossing_W)

    def render(self, view: CameraView, base_xy_m=(0.0, 0.0)) -> np.ndarray:
        """The view's RGB image (height, width, 3) uint8 of the current pose."""
        from pydrake.geometry import (
            ClippingRange, ColorRenderCamera, RenderCameraCore,
        )  # fmt: skip
        from pydrake.systems.sensors import CameraInfo

        if view.name not in self._cameras:
            core = RenderCameraCore("vtk", CameraInfo(view.width, view.height, view.fov_y_rad),
                                    ClippingRange(0.05, 60.0), self._RigidTransform())  # fmt: skip
            self._cameras[view.name] = ColorRenderCamera(core, False)
        X_WC = view_pose(view, base_xy_m)
        query = self.scene_graph.get_query_output_port().Eval(self.sg_context)
        image = query.RenderColorImage(self._cameras[view.name], self._world_frame, X_WC)
        return np.array(image.data[:, :, :3], copy=True)


def court_line_boxes(court) -> list[tuple[np.ndarray, tuple[float, float, float]]]:
    """(centre (3,), box size (3,)) of the singles lines of both halves, 40 mm wide, 2 mm above
    the floor so they are not z-fighting it."""
    x0, x1, y0, y1 = court.landing_region_C()
    out, w, h = [], LINE_WIDTH_M, 0.002
    for xa, xb in ((x0, x1), (-x1, -x0)):
        for y in (y0, y1):  # sidelines
            out.append((np.array([0.5 * (xa + xb), y, h / 2]), (xb - xa + w, w, h)))
        far = xb if xb > 0 else xa
        out.append((np.array([far, 0.5 * (y0 + y1), h / 2]), (w, y1 - y0 + w, h)))  # baseline
    return out
