"""[appearance] in the PsychoPy stimulus: the window captured under Xvfb against the model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from appearance_helpers import CENTRES, LUT, mass_and_centroid, model_mass, monitor_lines, spec, to_px
from pointlight_dsl import ir
from psychopy_window import capture, require_psychopy, xserver
from test_appearance import compiled


@pytest.fixture(scope="module")
def xdisplay():
    require_psychopy()
    return xserver()


def drawn(text: str, **options) -> tuple[np.ndarray, object]:
    from psychopy import logging, visual

    from pointlight_dsl.psychopy import DotStim

    logging.console.setLevel(logging.ERROR)
    display = compiled(text)
    win = visual.Window((640, 480), units="pix", color="black", fullscr=False, allowGUI=False, autoLog=False, screen=0)
    try:
        stim = DotStim(win, display, **options)
        win.colorSpace = "rgb255"
        win.color = stim.background_rgb255
        win.flip()
        stim.draw(0)
        return capture(win), stim
    finally:
        win.close()


@pytest.mark.parametrize("shape, size_px", [("gaussian", 3.0), ("gaussian", 1.6), ("disc", 4.0), ("disc", 2.3), ("square", 2.5)])
def test_psychopy_dots_have_the_models_mass_and_centroid(xdisplay, shape, size_px):
    image, _ = drawn(spec(f'shape = "{shape}"\nsize = "{size_px}px"'))
    for cx, cy in CENTRES:
        centre = to_px(cx, cy)
        mass, (mx, my) = mass_and_centroid(image, centre, 0, math.ceil(4 * size_px) + 3)
        assert mass / 255 == pytest.approx(model_mass(shape, size_px), rel=0.005)
        assert abs(mx - centre[0]) < 0.1 and abs(my - centre[1]) < 0.1


def test_psychopy_luminance_through_a_lookup_table_maps_back(xdisplay):
    monitor = ir.Monitor(LUT[0][1], LUT[-1][1], None, tuple(map(tuple, LUT)))
    cx, cy = to_px(*CENTRES[0])
    for want in (2.0, 12.3, 47.0, 99.9):
        image, _ = drawn(spec(f'shape = "square"\nsize = "3px"\nluminance = {want}\nbackground_luminance = 30', monitor_lines(lut=LUT)))
        assert round(image[int(cy), int(cx)]) == monitor.grey_level(want)
        assert round(image[2, 2]) == monitor.grey_level(30)


def test_psychopy_blends_in_luminance_with_a_monitor(xdisplay):
    text = spec('shape = "square"\nsize = "2.5px"\nluminance = 100\nbackground_luminance = 0.5', monitor_lines(gamma=2.0), dots=[(100.0, 100.0)])
    image, _ = drawn(text)
    assert abs(image[280, 197] - ir.Monitor(0.5, 100.0, 2.0).grey_level(0.5 + 99.5 * 0.5)) <= 1


def test_psychopy_dark_dots_on_a_light_background(xdisplay):
    image, stim = drawn(spec('shape = "gaussian"\nsize = "3px"\ncolor = "black"\nbackground = "white"'))
    assert stim.background_rgb255 == (255, 255, 255)
    cx, cy = to_px(*CENTRES[1])
    assert image[0, 0] == 255 and image[int(cy), int(cx)] < 40
    mass, _ = mass_and_centroid(255 - image, to_px(*CENTRES[1]), 0, 15)
    assert mass / 255 == pytest.approx(model_mass("gaussian", 3.0), rel=0.005)
