"""JSBSim's F-16 (``jsbsim`` from PyPI) behind one small interface.

- The stock model's flaperon bug is fixed in a patched copy **derived at run time** from the
  installed wheel into a cache folder (``f16.xml`` is GPL data: it is never committed here):
  ``fcs/flaperon-summer`` added left and right flaperon, so every roll input acted as a
  symmetric flap (a +-0.3 aileron doublet swung Nz from -1.2 to +4 G). The patch sums right and
  *minus* left (= 2 x trailing-edge flap) and scales that to the flap angle (0.1745 rad).
- Logs are silenced (``JSBSIM_DEBUG=0`` before construction, a do-nothing logger) and the output
  path is a temporary folder.
- Properties are read and written through :data:`PROPERTIES`, the one unit-conversion table
  (JSBSim property, our field, scale). A misspelt property *write* would silently create a new
  property in JSBSim, so writes go through :data:`COMMANDS` only.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

from coham.errors import CohamError

DEG = 180.0 / math.pi
#: (our field, JSBSim property, scale to our unit).
PROPERTIES: tuple[tuple[str, str, float], ...] = (
    ("nz_cg_g", "accelerations/Nz", 1.0),
    ("nz_pilot_g", "accelerations/n-pilot-z-norm", -1.0),  # -1 in level flight in JSBSim
    ("airspeed_true_kt", "velocities/vtrue-kts", 1.0),
    ("altitude_ft", "position/h-sl-ft", 1.0),
    ("climb_rate_ft_s", "velocities/h-dot-fps", 1.0),
    ("bank_deg", "attitude/phi-rad", DEG),
    ("pitch_deg", "attitude/theta-rad", DEG),
    ("heading_deg", "attitude/psi-rad", DEG),
    ("alpha_deg", "aero/alpha-rad", DEG),
    ("qbar_psf", "aero/qbar-psf", 1.0),
    ("q_rad_s", "velocities/q-rad_sec", 1.0),
    ("p_rad_s", "velocities/p-rad_sec", 1.0),
    ("lat_deg", "position/lat-geod-deg", 1.0),
    ("lon_deg", "position/long-gc-deg", 1.0),
)
#: (our command, JSBSim property, scale): elevator and aileron normalised [-1, 1] (elevator
#: negative = nose up), throttle [0, 1] (0.5 = military power, 1 = full afterburner).
COMMANDS: dict[str, tuple[str, float]] = {
    "elevator_norm": ("fcs/elevator-cmd-norm", 1.0),
    "aileron_norm": ("fcs/aileron-cmd-norm", 1.0),
    "throttle_norm": ("fcs/throttle-cmd-norm", 1.0),
}

_SUMMER_OLD = '<summer name="fcs/flaperon-summer">\n    <input>fcs/left-flaperon-norm</input>'
_SUMMER_NEW = '<summer name="fcs/flaperon-summer">\n    <input>-fcs/left-flaperon-norm</input>'
_GAIN_OLD = (
    '<pure_gain name="fcs/flaperon-mix-rad">\n    <input>fcs/flaperon-summer</input>\n    <gain>1.4324</gain>'
)
_GAIN_NEW = (
    '<pure_gain name="fcs/flaperon-mix-rad">\n    <input>fcs/flaperon-summer</input>\n    <gain>0.1745</gain>'
)


class AircraftError(CohamError, RuntimeError):
    """The flight-dynamics engine could not be set up or left its envelope."""


def _jsbsim():
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    try:
        import jsbsim
    except ImportError:
        raise AircraftError(
            "the flight simulation needs JSBSim, which is not installed: pip install 'coham[sim]' "
            "(make install does this)"
        ) from None

    class _Quiet(jsbsim.FGLogger):
        def set_level(self, level):  # noqa: D401 - JSBSim logger interface
            pass

        def message(self, message):
            pass

        def format(self, format):
            pass

        def flush(self):
            pass

    try:
        jsbsim.set_logger(_Quiet())
    except (AttributeError, TypeError):  # pragma: no cover - older jsbsim without loggers
        pass
    return jsbsim


def cache_dir() -> Path:
    """Where derived models live: ``$COHAM_CACHE`` or ``~/.cache/coham``."""
    return Path(os.environ.get("COHAM_CACHE", Path.home() / ".cache" / "coham"))


#: The manifest of a derived model folder: every file's path and sha256.
MANIFEST = "coham-manifest.json"


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _intact(root: Path) -> bool:
    """Whether every file the manifest lists is there with its recorded hash (a truncated,
    edited or half-deleted cache is not)."""
    try:
        listed = json.loads((root / MANIFEST).read_text())
        return bool(listed) and all(_sha256(root / rel) == digest for rel, digest in listed.items())
    except (OSError, ValueError, TypeError, AttributeError):
        return False


def patched_xml(src_root: Path, version: str) -> str:
    """The installed wheel's ``f16.xml`` with the flaperon patch applied."""
    try:
        xml = (src_root / "aircraft" / "f16" / "f16.xml").read_text()
    except OSError as e:
        raise AircraftError(f"jsbsim {version}: cannot read its f16 model: {e}") from None
    if xml.count(_SUMMER_OLD) != 1 or xml.count(_GAIN_OLD) != 1:
        raise AircraftError(
            f"jsbsim {version}: f16.xml does not have the expected flaperon summer; "
            "the patch does not apply (was the model fixed upstream? check docs/physics.md §4)"
        )
    return xml.replace(_SUMMER_OLD, _SUMMER_NEW).replace(_GAIN_OLD, _GAIN_NEW)


def patched_root(cache: Path | None = None) -> Path:
    """A JSBSim root folder with the flaperon-fixed F-16, derived from the installed wheel.

    The folder's name carries the hash of the patched model, so a new jsbsim or a changed patch
    gets a new folder; every file's hash is kept in a manifest and checked on each use, so a
    truncated or altered cache is derived again. Written atomically (a temporary folder renamed
    into place).
    """
    jsbsim = _jsbsim()
    src_root = Path(jsbsim.get_default_root_dir())
    xml = patched_xml(src_root, jsbsim.__version__)
    digest = hashlib.sha256(xml.encode()).hexdigest()
    base = cache or cache_dir()
    root = base / f"jsbsim-{jsbsim.__version__}-f16-flaperon-fix-{digest[:16]}"
    if _intact(root):
        return root
    try:
        base.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".f16-", dir=base))
    except OSError as e:
        raise AircraftError(
            f"model cache {base}: cannot write there ({e.strerror or e}); "
            "set COHAM_CACHE to a writable folder"
        ) from None
    try:
        (tmp / "aircraft" / "f16").mkdir(parents=True)
        for name in ("engine", "systems"):
            shutil.copytree(src_root / name, tmp / name)
        for item in (src_root / "aircraft" / "f16").iterdir():
            dest = tmp / "aircraft" / "f16" / item.name
            if item.name == "f16.xml":
                dest.write_text(xml)
            elif item.is_dir():
                shutil.copytree(item, dest)
            else:
                shutil.copy2(item, dest)
        files = sorted(p for p in tmp.rglob("*") if p.is_file())
        manifest = {p.relative_to(tmp).as_posix(): _sha256(p) for p in files}
        (tmp / MANIFEST).write_text(json.dumps(manifest, indent=1))
        if root.exists():  # damaged: move it aside, then out of the way
            stale = Path(tempfile.mkdtemp(prefix=".stale-", dir=base))
            root.rename(stale / "model")
            shutil.rmtree(stale, ignore_errors=True)
        try:
            tmp.rename(root)
        except OSError:  # another process won the race: use theirs
            shutil.rmtree(tmp, ignore_errors=True)
    except OSError as e:
        shutil.rmtree(tmp, ignore_errors=True)
        raise AircraftError(f"model cache {base}: could not derive the patched model: {e}") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if not _intact(root):
        raise AircraftError(f"model cache {root}: the derived model does not match its manifest")
    return root


class F16:
    """The JSBSim F-16 at a fixed step, trimmed in level flight, with the FBW override on so
    our Nz-command law drives the elevator.

    Parameters
    ----------
    dt_s : float
        Integration step [s] (default 1/120).
    patched : bool
        Use the flaperon-fixed model (default). ``False`` loads the stock model, for comparison.
    fbw_override : bool
        Bypass the stock pitch/roll FCS (``fcs/fbw-override = 1``) so that commands act on the
        surfaces directly (our flight control law closes the loops).
    """

    def __init__(self, dt_s: float = 1 / 120, patched: bool = True, fbw_override: bool = True) -> None:
        jsbsim = _jsbsim()
        root = str(patched_root()) if patched else None
        self._out = tempfile.TemporaryDirectory(prefix="coham-jsbsim-")
        self.fdm = jsbsim.FGFDMExec(root)
        self.fdm.set_debug_level(0)
        self.fdm.set_output_path(self._out.name)
        if not self.fdm.load_model("f16"):
            raise AircraftError("jsbsim could not load the f16 model")
        self.fdm.set_dt(dt_s)
        self.dt_s = dt_s
        self.fbw_override = fbw_override
        self._props = [(f, self.fdm.get_property_manager().get_node(p, False), s) for f, p, s in PROPERTIES]
        if any(node is None for _, node, _ in self._props):
            missing = [
                p for (_, node, _), (_, p, _) in zip(self._props, PROPERTIES, strict=True) if node is None
            ]
            raise AircraftError(f"jsbsim f16: missing properties {missing}")
        self._cmd = {k: self.fdm.get_property_manager().get_node(p, False) for k, (p, _) in COMMANDS.items()}

    def trim(
        self,
        airspeed_kt: float = 400.0,
        altitude_ft: float = 3000.0,
        heading_deg: float = 0.0,
        lat_deg: float = 36.0,
        lon_deg: float = -113.8,
    ) -> dict[str, float]:
        """Initialise and fully trim in level flight; returns the state."""
        f = self.fdm
        f["ic/vt-kts"] = airspeed_kt
        f["ic/h-sl-ft"] = altitude_ft
        f["ic/gamma-deg"] = 0.0
        f["ic/psi-true-deg"] = heading_deg
        f["ic/lat-geod-deg"] = lat_deg
        f["ic/long-gc-deg"] = lon_deg
        f["fcs/fbw-override"] = 1.0 if self.fbw_override else 0.0  # trim the surfaces we will fly
        f.run_ic()
        f["propulsion/set-running"] = -1
        try:
            f["simulation/do_simple_trim"] = 1
        except Exception as e:  # JSBSim raises a generic error when trim fails
            raise AircraftError(f"trim at {airspeed_kt} kt, {altitude_ft} ft failed: {e}") from None
        self.trim_throttle_norm = float(f["fcs/throttle-cmd-norm"])
        self.trim_elevator_norm = float(f["fcs/elevator-cmd-norm"])
        return self.read()

    def command(self, elevator_norm: float, aileron_norm: float, throttle_norm: float) -> None:
        """Set the surface commands (see :data:`COMMANDS`)."""
        self._cmd["elevator_norm"].set_double_value(elevator_norm)
        self._cmd["aileron_norm"].set_double_value(aileron_norm)
        self._cmd["throttle_norm"].set_double_value(throttle_norm)

    def step(self) -> None:
        if not self.fdm.run():
            raise AircraftError("jsbsim stopped (run() returned false)")

    def read(self) -> dict[str, float]:
        """The state in our units (see :data:`PROPERTIES`)."""
        return {f: node.get_double_value() * s for f, node, s in self._props}
