"""Whether PyBullet's GUI can open a window here, asked before it tries.

Why: on Linux PyBullet's GUI is an X11 window, and when it cannot reach an X server it prints
"cannot connect to X server" and ends the whole Python process (exit status 1), with no exception
to catch. Asking first turns that into a RuntimeError naming the cause and the headless way.
"""

from __future__ import annotations

import ctypes
import os
import sys

HEADLESS_ALTERNATIVE = (
    "on a machine without a display use render_mode='rgb_array' (or Simulation(gui=False)): PyBullet DIRECT "
    "with its Tiny renderer draws the same frames offscreen; or run under a virtual display (xvfb-run)"
)


def require_gui_display() -> None:
    """Raise RuntimeError unless an X display can be opened (Linux only).

    Wayland sessions serve PyBullet through XWayland, which sets DISPLAY, so DISPLAY is what counts.
    macOS and Windows windows do not need an X server and are not probed.
    """
    if not sys.platform.startswith("linux"):
        return
    display = os.environ.get("DISPLAY")
    if not display:
        raise RuntimeError(f"PyBullet's GUI needs an X display, but DISPLAY is not set; {HEADLESS_ALTERNATIVE}")
    try:
        xlib = ctypes.CDLL("libX11.so.6")
    except OSError as error:
        raise RuntimeError(
            f"PyBullet's GUI needs libX11, which cannot be loaded ({error}); {HEADLESS_ALTERNATIVE}"
        ) from None
    xlib.XOpenDisplay.restype = ctypes.c_void_p
    xlib.XOpenDisplay.argtypes = [ctypes.c_char_p]
    handle = xlib.XOpenDisplay(display.encode())
    if not handle:
        raise RuntimeError(
            f"PyBullet's GUI cannot connect to the X display DISPLAY={display!r}; {HEADLESS_ALTERNATIVE}"
        )
    xlib.XCloseDisplay.argtypes = [ctypes.c_void_p]
    xlib.XCloseDisplay(handle)


def gui_display_available() -> bool:
    """Whether :func:`require_gui_display` passes here (a PyBullet window can open)."""
    try:
        require_gui_display()
    except RuntimeError:
        return False
    return True
