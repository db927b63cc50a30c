"""``python -m training.motions``: synthesize the reference-stroke dataset, or plot one clip.

    python -m training.motions synthesize --out DIR [--only NAME ...]
    python -m training.motions show CLIP.npz|NAME [--out PNG]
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


def _show(args) -> int:
    from training.motions.plot import plot_clip

    path = Path(args.clip)
    if not path.exists() and (DEFAULT_DATASET_DIR / f"{args.clip}.npz").exists():
        path = DEFAULT_DATASET_DIR / f"{args.clip}.npz"
    try:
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
    p_show = sub.add_parser("show", help="plot one clip (PNG)")
    p_show.add_argument("clip", help="a .npz clip file, or a clip name of the default dataset")
    p_show.add_argument("--out", help="PNG path (default: CLIP_NAME.png in the current directory)")
    args = parser.parse_args(argv)
    return _synthesize(args) if args.command == "synthesize" else _show(args)


if __name__ == "__main__":
    sys.exit(main())
