"""``python -m training.motions``: synthesize the reference strokes, import retargeted human
clips, or plot one clip.

    python -m training.motions synthesize --out DIR [--only NAME ...]
    python -m training.motions import FILE.pkl --label forehand|backhand|jump_smash|footwork
                               --hit-times T [T ...] --out DIR [--name NAME] [--ignore-extra]
    python -m training.motions show CLIP.npz|NAME|FILE.pkl [--out PNG] [--label L]

``import`` reads a GMR-retargeted motion (``training.motions.gmr_loader``: a pickle with fps,
root_pos, root_rot (x, y, z, w), dof_pos, optional joint_names), resamples it to 50 Hz and
writes the project clip DIR/NAME.npz; a file that does not fit the robot is refused with what
is wrong (missing or extra joints, the frame rate, the joints outside their limits). Train
Stage 1 on such a directory with a ``--config`` file holding
``training: {stage1: {task: {dataset_dir: DIR}}}``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from training.motions.clip import DEFAULT_DATASET_DIR, ClipError, load_clip


def _synthesize(args) -> int:
    from tqdm import tqdm

    from training.motions.clip import save_clip
    from training.motions.strokes import default_scripts
    from training.motions.synthesizer import SynthesisError, synthesize_clip

    scripts = [s for s in default_scripts() if not args.only or s.name in args.only]
    unknown = set(args.only or ()) - {s.name for s in scripts}
    if unknown:
        print(f"unknown clip names: {sorted(unknown)}; known: "
              f"{[s.name for s in default_scripts()]}", file=sys.stderr)  # fmt: skip
        return 2
    total = sum(round(s.keys[-1].t_s * 50) + 1 for s in scripts)
    out = Path(args.out)
    with tqdm(total=total, unit="frame", desc="synthesizing") as bar:
        for s in scripts:
            bar.set_postfix_str(s.name)
            try:
                clip = synthesize_clip(s, progress=bar.update)
            except SynthesisError as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 1
            path = save_clip(clip, out / s.name)
            tqdm.write(f"{path}: {clip.label}, {clip.num_frames} frames, hits {clip.hit_frames}")
    return 0


def _read_gmr(path: Path, label: str, hit_times, name=None, ignore_extra: bool = False):
    """A GMR file as a clip; extra joints (names the robot does not have) are an error unless
    ``ignore_extra`` (hand joints of another retarget, say)."""
    import pickle

    from hb_drake.models.robot_table import JOINT_NAMES
    from training.motions.gmr_loader import GmrFormatError, gmr_dict_to_clip

    if not path.is_file():
        raise GmrFormatError(f"no GMR motion file at {path}")
    with path.open("rb") as f:
        data = pickle.load(f)  # a pickle runs code: import only motion files you trust
    names = next((data[k] for k in ("joint_names", "dof_names") if isinstance(data, dict)
                  and k in data), None)  # fmt: skip
    if names is not None and not ignore_extra:
        extra = [str(n) for n in names if str(n) not in JOINT_NAMES]
        if extra:
            raise GmrFormatError(f"{path}: joints the robot does not have: {extra} "
                                 f"(--ignore-extra drops them)")  # fmt: skip
    return gmr_dict_to_clip(data, name=name or path.stem, label=label,
                            hit_times_s=tuple(hit_times or ()), where=str(path))


def _import(args) -> int:
    from training.motions.clip import save_clip

    try:
        clip = _read_gmr(Path(args.file), args.label, args.hit_times, args.name,
                         args.ignore_extra)  # fmt: skip
    except ClipError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    path = save_clip(clip, Path(args.out) / clip.name)
    print(f"{path}: {clip.label}, {clip.num_frames} frames at {clip.fps:g} Hz, hits "
          f"{clip.hit_frames}")  # fmt: skip
    return 0


def _show(args) -> int:
    from training.motions.plot import plot_clip

    path = Path(args.clip)
    if not path.exists() and (DEFAULT_DATASET_DIR / f"{args.clip}.npz").exists():
        path = DEFAULT_DATASET_DIR / f"{args.clip}.npz"
    try:
        if path.suffix == ".pkl":
            clip = _read_gmr(path, args.label, args.hit_times, ignore_extra=True)
        else:
            clip = load_clip(path)
    except ClipError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    out = Path(args.out) if args.out else path.with_suffix(".png").name
    plot_clip(clip, out)
    print(f"wrote {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m training.motions", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p_syn = sub.add_parser("synthesize", help="build the reference strokes with Drake IK")
    p_syn.add_argument("--out", required=True, help="directory for the .npz clips")
    p_syn.add_argument("--only", nargs="*", help="clip names to build (default: all)")
    from training.motions.clip import STROKE_LABELS

    p_imp = sub.add_parser("import", help="a GMR-retargeted .pkl motion -> a project clip")
    p_imp.add_argument("file", help="the GMR .pkl file")
    p_imp.add_argument("--label", required=True, choices=STROKE_LABELS)
    p_imp.add_argument("--hit-times", type=float, nargs="+", default=[],
                       help="racket contact times t* (s from the file's first frame)")
    p_imp.add_argument("--out", required=True, help="dataset directory for the .npz clip")
    p_imp.add_argument("--name", default=None, help="clip name (default: the file's stem)")
    p_imp.add_argument("--ignore-extra", action="store_true",
                       help="drop joints the robot does not have instead of refusing the file")
    p_show = sub.add_parser("show", help="plot one clip (PNG)")
    p_show.add_argument("clip", help="a .npz clip, a clip name of the default dataset, or a "
                                     "GMR .pkl file")
    p_show.add_argument("--out", help="PNG path (default: CLIP_NAME.png in the current directory)")
    p_show.add_argument("--label", default="footwork", choices=STROKE_LABELS,
                        help="label of a GMR file (shown only)")
    p_show.add_argument("--hit-times", type=float, nargs="*", default=[])
    args = parser.parse_args(argv)
    return {"synthesize": _synthesize, "import": _import, "show": _show}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
