#!/usr/bin/python3
"""Draw the granular bed of a frame CSV to scale, or a sequence of frames as a movie.

    render.py FRAME.csv --color velocity|phi|spin --out bed.png [--profile PROFILE.csv]
    render.py --movie out.mp4 --frames-dir DIR [--profiles-dir DIR] [--color ...] [--fps 10]

FRAME.csv is the file written by shields::trajectory::write_frame_csv: '# key = value'
metadata lines (step, time, theta, width), then a header naming the columns (x, y, diameter
required; id, vx, vy, phi, fx, fy optional). The grains are drawn as circles of their true
diameter, periodic in x (a grain crossing x = 0 or x = W is drawn on both sides), with equal
aspect, coloured by the horizontal velocity v_x ('velocity') or the local packing fraction
('phi') or, for frictional runs, the angular velocity ('spin', a diverging map centred on 0).
The colour range holds the 1st to 99th percentile of the values (symmetric about 0 for spin), so
that a few saltating grains do not make the whole bed one colour; the grains beyond it take the
end colours and the colour bar says how many. PROFILE.csv, when given, has a header with columns y
and fluid_velocity (and may carry '# time = t', the time of its snapshot); the fluid velocity
profile is drawn beside the bed on the same y axis, titled with its own time when that is not the
frame's. A movie takes each frame's profile from --profiles-dir (files named as the frames). The
PNG is exactly --size pixels
(default: the bed to scale in the frame of its labels and colour bar, 1200 wide and as tall as the
bed needs; a bed too tall for that is drawn 1200 high and the image narrowed; 300 to 1200 a side).
See docs/trajectory-formats.md. Exit status: 0 on success, 2 on bad input.
"""

import argparse
import csv
import glob
import os
import shutil
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

FIELDS = {
    # --color name: (column, colour-bar label, colour map)
    "velocity": ("vx", r"$v_x / V_s$", "viridis"),
    "phi": ("phi", r"$\phi$", "magma"),
    "spin": ("omega", r"$\omega\,\tau_s$", "coolwarm"),
}


MAX_SIDE = 10000  # pixels; matplotlib's Agg canvas and the memory of one RGBA image bound it

# Exit statuses, as the shields command's (README "Failure behaviour").
EXIT_BAD_INPUT, EXIT_IO_FAILURE, EXIT_OUT_OF_MEMORY = 2, 5, 6


class InputError(Exception):
    """A problem with the user's files or options (exit status 2)."""


def read_table(path):
    """Reads a CSV with '#' comment lines; returns (metadata dict, {column: float array})."""
    metadata, rows, header = {}, [], None
    try:
        handle = open(path, newline="")
    except OSError as error:
        raise InputError(f"{path}: cannot open: {error.strerror}") from error
    with handle:
        for number, line in enumerate(handle, start=1):
            text = line.strip()
            if not text:
                continue
            if text.startswith("#"):
                key, equals, value = text[1:].partition("=")
                if equals:
                    metadata[key.strip()] = value.strip()
                continue
            fields = [field.strip() for field in next(csv.reader([text]))]
            if header is None:
                header = fields
                continue
            if len(fields) != len(header):
                raise InputError(f"{path}:{number}: expected {len(header)} columns, "
                                 f"found {len(fields)}")
            try:
                rows.append([float(field) for field in fields])
            except ValueError as error:
                raise InputError(f"{path}:{number}: non-numeric field ({error})") from error
    if header is None:
        raise InputError(f"{path}: missing header line")
    table = np.array(rows, dtype=float).reshape(len(rows), len(header))
    return metadata, {name: table[:, k] for k, name in enumerate(header)}


def read_frame(path):
    metadata, columns = read_table(path)
    for name in ("x", "y", "diameter"):
        if name not in columns:
            raise InputError(f"{path}: no '{name}' column")
    if "width" not in metadata:
        raise InputError(f"{path}: no '# width = W' line")
    n = len(columns["x"])
    frame = {name: columns.get(name, np.zeros(n)) for name in ("x", "y", "diameter", "vx", "phi")}
    if "omega" in columns:
        frame["omega"] = columns["omega"]
    frame["width"] = float(metadata["width"])
    frame["time"] = float(metadata.get("time", "nan"))
    frame["theta"] = float(metadata.get("theta", "nan"))
    return frame


def read_profile(path):
    """(y, fluid velocity, the snapshot's time or NaN)."""
    metadata, columns = read_table(path)
    for name in ("y", "fluid_velocity"):
        if name not in columns:
            raise InputError(f"{path}: no '{name}' column")
    return columns["y"], columns["fluid_velocity"], float(metadata.get("time", "nan"))


def periodic_circles(frame):
    """Circles for every grain, plus an image for grains that cross x = 0 or x = W."""
    width = frame["width"]
    circles, grain_of_circle = [], []
    for i, (x, y, d) in enumerate(zip(frame["x"], frame["y"], frame["diameter"])):
        r = 0.5 * d
        for shift in (0.0, -width, width):
            cx = x + shift
            if cx + r > 0.0 and cx - r < width:
                circles.append(Circle((cx, y), r))
                grain_of_circle.append(i)
    return circles, np.array(grain_of_circle, dtype=int)


def bed_height(frame):
    if len(frame["y"]) == 0:
        return 1.0
    return float(np.max(frame["y"] + 0.5 * frame["diameter"])) * 1.05


def draw_bed(axes, frame, field, limits):
    """The bed; returns the collection, the colour-bar label (with the number of grains beyond
    the colour range) and the colour bar's `extend`."""
    require_field([frame], field)
    column, label, colormap = FIELDS[field]
    circles, grain_of_circle = periodic_circles(frame)
    collection = PatchCollection(circles, cmap=colormap, edgecolor="black", linewidth=0.2)
    collection.set_array(frame[column][grain_of_circle])
    collection.set_clim(*limits)
    below = int(np.sum(frame[column] < limits[0]))
    above = int(np.sum(frame[column] > limits[1]))
    if below or above:
        label += f" ({below + above} grains beyond the range)"
    extend = {(True, True): "both", (True, False): "min", (False, True): "max"}.get(
        (below > 0, above > 0), "neither")
    axes.add_collection(collection)
    axes.set_xlim(0.0, frame["width"])
    axes.set_ylim(0.0, bed_height(frame))
    axes.set_aspect("equal")
    axes.set_xlabel(r"$x / D_s$")
    axes.set_ylabel(r"$y / D_s$")
    axes.set_title(rf"$t = {frame['time']:.4g}\,\tau_s$,  $\Theta = {frame['theta']:.4g}$")
    return collection, label, extend


def draw_profile(axes, profile, top, frame_time):
    y, fluid_velocity, time = profile
    axes.plot(fluid_velocity, y, color="tab:blue")
    axes.set_ylim(0.0, top)
    axes.set_xlabel(r"fluid velocity $/ V_s$")
    axes.set_ylabel(r"$y / D_s$")
    axes.grid(alpha=0.3)
    # The profile is the snapshot nearest the frame: say when it is of another time.
    if np.isfinite(time) and not np.isclose(time, frame_time, rtol=1e-9, atol=1e-9):
        axes.set_title(rf"profile at $t = {time:.4g}\,\tau_s$", fontsize="small")


def require_field(frames, field):
    column = FIELDS[field][0]
    if any(column not in frame for frame in frames):
        raise InputError(f"--color {field}: the frames have no '{column}' column (angular "
                         "velocities are written by frictional runs, model.friction > 0)")


def color_limits(frames, field):
    """The 1st to 99th percentile of the values (the whole range for fewer than 100 values), and
    for spin the range symmetric about 0 that holds 99 % of |ω|."""
    require_field(frames, field)
    column = FIELDS[field][0]
    values = np.concatenate([frame[column] for frame in frames])
    values = values[np.isfinite(values)]
    if values.size == 0:
        return 0.0, 1.0
    robust = values.size >= 100
    if field == "spin":
        m = float(np.percentile(np.abs(values), 99) if robust else np.max(np.abs(values)))
        return (-m, m) if m > 0 else (-0.5, 0.5)
    low, high = (np.percentile(values, [1, 99]) if robust else (np.min(values), np.max(values)))
    low, high = float(low), float(high)
    return (low, high) if high > low else (low - 0.5, high + 0.5)


# The frame around the bed, in inches (text scales with the dpi as the margins do): tick labels and
# the axis label left, the colour bar right, the x label below, the title above; with a profile,
# a gap and the profile panel beside the colour bar.
LEFT, BOTTOM, TOP = 0.75, 0.6, 0.45
BAR_PAD, BAR, BAR_LABELS = 0.12, 0.2, 0.75
PROFILE_GAP, PROFILE, PROFILE_RIGHT = 0.75, 2.2, 0.3


def margins(profile, dpi, width_px, height_px):
    """The frame in pixels: (left, right, bottom, top, across), the right side holding the colour
    bar (and the profile). On a small image the frame shrinks, by the factor `across` sideways, so
    that the bed keeps a fifth of each side."""
    right = BAR_PAD + BAR + BAR_LABELS
    if profile is not None:
        right += PROFILE_GAP + PROFILE + PROFILE_RIGHT
    across = min(1.0, 0.8 * width_px / ((LEFT + right) * dpi))
    down = min(1.0, 0.8 * height_px / ((BOTTOM + TOP) * dpi))
    return LEFT * dpi * across, right * dpi * across, BOTTOM * dpi * down, TOP * dpi * down, across


def size_for(frame, profile, top, dpi):
    """The default image size: the bed drawn to scale in a frame of its labels, colour bar (and
    profile), 1200 pixels wide and as tall as the bed needs; a bed too tall for 1200 pixels is
    drawn 1200 high and the image narrowed to it. Each side between 300 and 1200 pixels."""
    left, right, bottom, upper, _ = margins(profile, dpi, 1200, 1200)
    aspect = top / max(frame["width"], 1e-9)
    width_px = 1200.0
    height_px = (width_px - left - right) * aspect + bottom + upper
    if height_px > 1200:
        height_px = 1200.0
        width_px = (height_px - bottom - upper) / aspect + left + right
    return int(min(1200, max(300, round(width_px)))), int(min(1200, max(300, round(height_px))))


def render(frame, field, out, size, dpi, limits, profile=None):
    top = bed_height(frame)
    if profile is not None and len(profile[0]):
        top = max(top, float(np.max(profile[0])))
    width_px, height_px = size or size_for(frame, profile, top, dpi)
    figure = plt.figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi)
    left, right, bottom, upper, across = margins(profile, dpi, width_px, height_px)
    inch = dpi * across / width_px  # an inch of the frame, as a fraction of the image width
    # The bed fills the rest; its equal aspect shrinks it inside that box when --size has another
    # shape, against the colour bar.
    bed_axes = figure.add_axes([left / width_px, bottom / height_px,
                                (width_px - left - right) / width_px,
                                (height_px - bottom - upper) / height_px], anchor="E")
    bar_axes = figure.add_axes([0, 0, 1, 1])
    profile_axes = figure.add_axes([0, 0, 1, 1]) if profile is not None else None
    collection, label, extend = draw_bed(bed_axes, frame, field, limits)
    if profile_axes is not None:
        bed_axes.set_ylim(0.0, top)
        draw_profile(profile_axes, profile, top, frame["time"])
    figure.colorbar(collection, cax=bar_axes, label=label, extend=extend)
    figure.canvas.draw()  # applies the bed's equal aspect
    bed = bed_axes.get_position()
    x = bed.x1 + BAR_PAD * inch
    bar_axes.set_position([x, bed.y0, BAR * inch, bed.height])
    if profile_axes is not None:
        x += (BAR + BAR_LABELS + PROFILE_GAP) * inch
        profile_axes.set_position([x, bed.y0, PROFILE * inch, bed.height])
    figure.savefig(out, dpi=dpi)
    plt.close(figure)


def make_movie(args):
    paths = sorted(glob.glob(os.path.join(args.frames_dir, "*.csv")))
    if not paths:
        raise InputError(f"{args.frames_dir}: no frame CSV files")
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        raise InputError("ffmpeg not found on PATH (apt-get install ffmpeg)")
    frames = [read_frame(path) for path in paths]
    limits = args.limits or color_limits(frames, args.color)
    # Each frame's profile from --profiles-dir (the file named as its frame), else --profile.
    fixed = read_profile(args.profile) if args.profile else None
    profiles = []
    for path in paths:
        own = os.path.join(args.profiles_dir, os.path.basename(path)) if args.profiles_dir else ""
        profiles.append(read_profile(own) if own and os.path.exists(own) else fixed)
    panel = next((p for p in profiles if p is not None), None)
    if panel is not None:  # every frame gets the panel (an empty one where it has no profile)
        profiles = [p if p is not None else (np.array([]), np.array([]), np.nan) for p in profiles]
    # One size for every frame (the encoder needs it): the tallest the frames need.
    size = args.size or max((size_for(frame, panel, bed_height(frame), args.dpi)
                             for frame in frames), key=lambda wh: wh[1])
    with tempfile.TemporaryDirectory() as images:
        for k, frame in enumerate(frames):
            render(frame, args.color, os.path.join(images, f"frame_{k:06d}.png"), size,
                   args.dpi, limits, profiles[k])
        command = [ffmpeg, "-y", "-loglevel", "error", "-framerate", str(args.fps),
                   "-i", os.path.join(images, "frame_%06d.png"),
                   "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", args.movie]
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise InputError(f"ffmpeg failed: {result.stderr.strip()}")


def parse_size(text):
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"size '{text}' is not WIDTHxHEIGHT") from error
    if width <= 0 or height <= 0:
        raise argparse.ArgumentTypeError(f"size '{text}' is not positive")
    if width > MAX_SIDE or height > MAX_SIDE:
        raise argparse.ArgumentTypeError(
            f"size '{text}': at most {MAX_SIDE} pixels a side (the image is held in memory)")
    return width, height


def parse_arguments(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("frame", nargs="?", help="frame CSV (write_frame_csv)")
    parser.add_argument("--color", choices=sorted(FIELDS), default="velocity")
    parser.add_argument("--out", default="bed.png", help="output PNG (default bed.png)")
    parser.add_argument("--profile", help="CSV with columns y, fluid_velocity")
    parser.add_argument("--size", type=parse_size, default=None,
                        help="image size in pixels, WIDTHxHEIGHT (default: the bed to scale, "
                             "1200 wide and as tall as it needs, or 1200 high for a tall bed)")
    parser.add_argument("--dpi", type=float, default=100.0)
    parser.add_argument("--limits", type=float, nargs=2, metavar=("MIN", "MAX"),
                        help="colour-bar range (default: the 1st to 99th percentile of the "
                             "values, symmetric about 0 for spin)")
    parser.add_argument("--movie", help="output movie (e.g. out.mp4); needs --frames-dir")
    parser.add_argument("--frames-dir", help="directory of frame CSVs, rendered in name order")
    parser.add_argument("--profiles-dir",
                        help="directory of each frame's profile CSV, named as its frame")
    parser.add_argument("--fps", type=float, default=10.0)
    args = parser.parse_args(argv)
    if args.movie and not args.frames_dir:
        parser.error("--movie needs --frames-dir")
    if not args.movie and not args.frame:
        parser.error("give a FRAME.csv, or --movie with --frames-dir")
    return args


def main(argv):
    args = parse_arguments(argv)
    try:
        if args.movie:
            make_movie(args)
        else:
            frame = read_frame(args.frame)
            limits = args.limits or color_limits([frame], args.color)
            profile = read_profile(args.profile) if args.profile else None
            render(frame, args.color, args.out, args.size, args.dpi, limits, profile)
    except InputError as error:
        print(f"render.py: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:
        print(f"render.py: I/O failure: {error}", file=sys.stderr)
        return EXIT_IO_FAILURE
    except MemoryError:
        print("render.py: out of memory", file=sys.stderr)
        return EXIT_OUT_OF_MEMORY
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
