"""The switching robot as a movie: frames, the wheels' colours at the events, limits, files."""

import numpy as np
import pytest
from PIL import Image

import omni_analysis as oa
from omni_analysis.plotting import animation
from omni_analysis.plotting._style import RADIUS_COLORS

P = oa.RobotParameters.paper()
REF = oa.paper_case(1)


@pytest.fixture(scope="module")
def run():
    """Case 1 over 14 s: many switches, and a slide from 12.7 s."""
    return oa.simulate(P, REF, 14.0)


def _rgb(color):
    return tuple(int(color[k : k + 2], 16) for k in (1, 3, 5))


def test_gif_has_a_frame_per_tenth_of_a_second(run, tmp_path):
    movie = oa.animate(run, tmp_path / "robot.gif", reference=REF, width=200, t_max=2.0)
    assert (movie.writer, movie.frames, movie.fps) == ("pillow", 21, 10.0)
    with Image.open(tmp_path / "robot.gif") as im:
        assert im.format == "GIF" and im.n_frames == 21 and im.size == movie.size == (200, 260)
        assert im.info["duration"] == 100
    assert movie.nbytes == (tmp_path / "robot.gif").stat().st_size


def test_wheels_show_their_contact_radius_at_each_event(run, tmp_path):
    """Frame by frame, the pixel at each wheel's contact shows the colour of its radius: the
    frames on either side of a switch show ``radius_before`` and ``radius_after``."""
    fps, t_max = 10.0, 14.0
    movie = oa.animate(run, tmp_path / "r.gif", width=360, fps=fps, t_max=t_max)
    times = run.t0 + np.arange(movie.frames) / fps
    renderer = animation.FrameRenderer(run, times, 360)  # the same geometry as the file's
    names = {P.D_in: "D_in", P.D_out: "D_out"}
    checked = 0
    with Image.open(tmp_path / "r.gif") as im:
        frames = []
        for k in range(movie.frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")))
    for e in run.events_of("switch"):
        before, after = np.searchsorted(times, e.time) - 1, np.searchsorted(times, e.time)
        if before < 0 or after >= len(times):
            continue
        same_wheel = [
            f for f in run.events_of(wheel=e.wheel) if times[before] < f.time < times[after]
        ]
        if len(same_wheel) != 1:  # another event of this wheel between the two frames
            continue
        for k, radius in ((before, e.radius_before), (after, e.radius_after)):
            x, y = np.round(renderer.contact_points(k)[e.wheel - 1]).astype(int)
            assert tuple(frames[k][y, x]) == _rgb(RADIUS_COLORS[names[radius]]), (e, k)
        checked += 1
    assert checked > 40
    sliding = [s for s in run.sliding if s.end - s.start > 0.1 / fps]
    for s in sliding:  # a frame inside a slide shows the sliding colour
        ks = np.nonzero((times > s.start) & (times < s.end))[0]
        for k in ks:
            x, y = np.round(renderer.contact_points(k)[s.wheel - 1]).astype(int)
            assert tuple(frames[k][y, x]) == _rgb(RADIUS_COLORS["sliding"])
    assert renderer.state_of(0) == ["D_out", "D_out", "D_out"]  # phi(0) = 0: mode 8


def test_a_30_second_run_stays_small(tmp_path):
    ref = oa.paper_case(2)
    res = oa.simulate(P, ref, 30.0)
    avg = oa.simulate(P, ref, 30.0, model="average")
    movie = oa.animate(res, tmp_path / "c2.gif", reference=ref, average=avg)
    assert movie.frames == 301 and movie.nbytes < 3_000_000


@pytest.mark.slow
@pytest.mark.parametrize("fps", [10.0, 30.0])
def test_the_largest_animation_allowed_stays_under_3_mb(tmp_path, fps):
    ref = oa.paper_case(2)
    res = oa.simulate(P, ref, 30.0)
    avg = oa.simulate(P, ref, 30.0, model="average")
    frames = int(30 * fps) + 1
    most = min(animation.MAX_SIZE, animation.MAX_FRAME_WIDTHS // frames)  # 1000 or 444 px
    big = oa.animate(res, tmp_path / "big.gif", reference=ref, average=avg, fps=fps, width=most)
    assert big.frames == frames and big.size[0] == most and big.nbytes < 3_000_000


def test_mp4_through_ffmpeg(run, tmp_path):
    program = animation.ffmpeg_program()
    if program is None:
        pytest.skip("no ffmpeg here")
    import imageio_ffmpeg

    movie = oa.animate(run, tmp_path / "robot.mp4", width=200, t_max=1.0)
    assert movie.writer == "ffmpeg" and movie.ffmpeg == program
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(tmp_path / "robot.mp4"))
    assert frames == movie.frames == 11 and seconds == pytest.approx(1.1, abs=0.05)


def test_mp4_without_ffmpeg_is_refused(run, tmp_path, monkeypatch):
    monkeypatch.setattr(animation, "ffmpeg_program", lambda: None)
    with pytest.raises(ValueError, match=r"an \.mp4 needs ffmpeg and none was found"):
        oa.animate(run, tmp_path / "robot.mp4")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"fps": 60.0}, r"fps must be a number in \(0, 30\]"),
        ({"fps": 0}, r"fps must be a number in \(0, 30\]"),
        ({"speed": -1.0}, r"speed must be a number in \(0, 10000\]"),
        ({"width": 50}, "width must be a whole number of pixels from 120 to 1000"),
        ({"width": 300.5}, "width must be a whole number of pixels"),
        ({"speed": 0.01}, "the animation would have 14001 frames, more than 1800: raise speed"),
        ({"fps": 30.0, "width": 1000}, "would have 421 frames 1000 px wide: frames times width"),
        ({"reference": "circle"}, "reference must be a Reference"),
        ({"average": REF}, "average must be a SimulationResult"),
    ],
)
def test_bad_arguments_are_named(run, tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=message):
        oa.animate(run, tmp_path / "a.gif", **kwargs)
    assert list(tmp_path.iterdir()) == []


def test_bad_paths_are_refused(run, tmp_path):
    with pytest.raises(ValueError, match=r"path must end in \.gif or \.mp4; got '.*a\.avi'"):
        oa.animate(run, tmp_path / "a.avi")
    with pytest.raises(ValueError, match=r"path: the folder .* does not exist"):
        oa.animate(run, tmp_path / "no" / "a.gif")
    with pytest.raises(ValueError, match="result must be a SimulationResult"):
        oa.animate("run", tmp_path / "a.gif")


def test_a_failure_while_writing_leaves_nothing(run, tmp_path, monkeypatch):
    calls = []

    def broken(self, k):
        calls.append(k)
        if k == 5:
            raise RuntimeError("disk full")
        return Image.new("P", self.size)

    monkeypatch.setattr(animation.FrameRenderer, "indexed", broken)
    (tmp_path / "old.gif").write_bytes(b"GIF89a old")
    with pytest.raises(RuntimeError, match="disk full"):
        oa.animate(run, tmp_path / "old.gif", t_max=2.0)
    assert [p.name for p in tmp_path.iterdir()] == ["old.gif"]
    assert (tmp_path / "old.gif").read_bytes() == b"GIF89a old" and calls[-1] == 5


def test_the_average_models_ghost_shows_where_it_covers_the_body():
    """At t = 0 both models start in one pose: the ghost's outline was hidden under the
    detailed body (10 % of the ring orange); dashed over it, both show on the body's ring."""
    short = oa.simulate(P, REF, 1.0)
    average = oa.simulate(P, REF, 1.0, model="average")
    renderer = animation.FrameRenderer(short, np.array([0.0]), 360, average=average)
    frame = np.asarray(renderer.frame(0).convert("RGB"))
    (centre,) = renderer.to_pixels(short.states[:2, :1].T)
    scale = float(np.linalg.norm(renderer.to_pixels([[1.0, 0.0]]) - renderer.to_pixels([[0, 0]])))
    radius = renderer.body_radius * scale

    def share_of_ring(color):
        angles = np.linspace(0.0, 2 * np.pi, 720, endpoint=False)
        shown = 0
        for a in angles:
            ring = [
                centre + (radius + dr) * np.array([np.cos(a), np.sin(a)])
                for dr in (-1.5, -0.5, 0.5, 1.5)
            ]
            shown += any(tuple(frame[y, x]) == color for x, y in np.round(ring).astype(int))
        return shown / len(angles)

    assert share_of_ring(_rgb("#E69F00")) > 0.35  # the ghost (orange)
    assert share_of_ring((90, 90, 90)) > 0.35  # the detailed body's outline (grey)
