"""Find and load MJCF models: bundled ones by name, or any MJCF file by path.

Bundled models live in ``models/<name>/<name>.xml`` at the top of the repository and are
package data of the wheel; :func:`attitude_lab.resources.models_dir` finds them (override the
folder with the environment variable ``ATTITUDE_LAB_MODELS``). Every user error — a missing
file, malformed MJCF, an unknown name, a model with nothing that moves — is raised as
:class:`attitude_lab.errors.ModelError` with one clear message (MuJoCo's own text, with the
file and line, for malformed MJCF).

Models are compiled through :class:`mujoco.MjSpec`, and the spec is remembered for the
compiled model (:func:`spec_for`): the harness needs it to build its capture copy (extra frame
sensors, see :mod:`attitude_lab.sim.harness`) and to save the model's XML.
"""

from __future__ import annotations

import os
import re
import weakref
from pathlib import Path

import mujoco

from attitude_lab import resources
from attitude_lab.errors import ModelError

#: Environment variable naming the folder of bundled models.
MODELS_ENV = resources.MODELS_ENV

# id(model) -> (weakref to the model, its MjSpec). MjModel cannot carry attributes.
_SPECS: dict[int, tuple[weakref.ref, mujoco.MjSpec]] = {}


def models_dir() -> Path:
    """The folder holding the bundled models (:func:`attitude_lab.resources.models_dir`)."""
    return resources.models_dir()


def _bundled() -> dict[str, Path]:
    root = models_dir()
    if not root.is_dir():
        return {}
    out = {}
    for d in sorted(root.iterdir()):
        xml = d / f"{d.name}.xml"
        if d.is_dir() and xml.is_file():
            out[d.name] = xml
    return out


def _description(name: str, xml: Path) -> str:
    """One line: the README's first line of prose (or its title), else the first XML comment."""
    readme = xml.parent / "README.md"
    if readme.is_file():
        lines = [ln.strip() for ln in readme.read_text(encoding="utf-8").splitlines()]
        lines = [ln for ln in lines if ln]
        for ln in lines:
            text = ln.lstrip("#").strip()
            # skip a bare title ("# free_body") and badges/images
            if not text or text.startswith(("!", "[!", "<")) or text.strip("`*_ ") == name:
                continue
            return _shorten(text)
    try:
        m = re.search(r"<!--(.*?)-->", xml.read_text(encoding="utf-8"), re.S)
    except OSError:
        m = None
    if m:
        first = next((ln.strip() for ln in m.group(1).splitlines() if ln.strip()), "")
        if first:
            return _shorten(first)
    return ""


def _shorten(text: str, n: int = 100) -> str:
    text = re.sub(r"\s+", " ", text)
    return text if len(text) <= n else text[: n - 1] + "…"


def list_models() -> list[tuple[str, str]]:
    """Bundled models as ``(name, one_line_description)``, sorted by name."""
    return [(name, _description(name, xml)) for name, xml in _bundled().items()]


def model_path(name_or_path: str | os.PathLike) -> Path:
    """Resolve a bundled model name or an MJCF path to the XML file to load.

    Raises
    ------
    ModelError
        The path does not exist, or the name is not a bundled model (the message lists them).
    """
    s = os.fspath(name_or_path)
    bundled = _bundled()
    looks_like_path = (os.sep in s or "/" in s or s.lower().endswith(".xml")
                       or s.startswith("."))
    if not looks_like_path and s in bundled:
        return bundled[s]
    p = Path(s).expanduser()
    if p.is_dir():
        cand = p / f"{p.name}.xml"
        if cand.is_file():
            return cand
        raise ModelError(f"{p} is a folder without {p.name}.xml; give the MJCF file itself")
    if p.is_file():
        return p
    if looks_like_path:
        raise ModelError(f"model file not found: {p}")
    known = ", ".join(bundled) or f"none found in {models_dir()}"
    raise ModelError(f"unknown model {s!r}: not a bundled model (known: {known}) "
                     f"and no such file")


#: tinyxml2's parse errors (``XML_ERROR_<name>``) in words, with what usually causes them.
_XML_HINTS = {
    "PARSING": "not well-formed (an element opened but never closed? the file must end "
               "with </mujoco>)",
    "MISMATCHED_ELEMENT": "a closing tag does not match the open element {element}",
    "PARSING_ATTRIBUTE": "a malformed attribute in {element} (values need quotes: "
                         'size="0.1")',
    "PARSING_ELEMENT": "a malformed tag in {element} (a stray < or a missing >?)",
    "PARSING_COMMENT": "a comment that is never closed (<!-- needs -->)",
    "PARSING_TEXT": "text outside any element (is this an MJCF file?)",
    "PARSING_DECLARATION": "a malformed <?xml ...?> declaration",
    "PARSING_CDATA": "a CDATA section that is never closed",
    "PARSING_UNKNOWN": "a tag it cannot read (<! ... > other than a comment or CDATA)",
    "EMPTY_DOCUMENT": "no element in the file; expected <mujoco> ... </mujoco>",
    "ELEMENT_DEPTH_EXCEEDED": "elements nested too deeply",
}


def _mujoco_message(path: Path, err: Exception) -> str:
    """MuJoCo's compiler/parser message on one line, with the file name in front."""
    text = str(err).strip()
    # tinyxml2: "XML parse error 14:\nError=XML_ERROR_MISMATCHED_ELEMENT ... Line number=3: ..."
    m = re.search(r"Error=XML_ERROR_(\w+).*?Line number=(\d+)(?::\s*(.*))?", text, re.S)
    if m:
        rest = (m.group(3) or "").strip()
        element = re.search(r"XMLElement name=(\S+)", rest)
        hint = _XML_HINTS.get(m.group(1))
        if hint is not None:
            what = hint.format(element=f"<{element.group(1)}>" if element else "an element")
        else:
            what = m.group(1).lower().replace("_", " ") + (f" ({rest})" if rest else "")
        return f"{path}:{m.group(2)}: malformed XML: {what}"
    if re.search(r"ParseXML: empty file", text):
        return f"{path}: the file is empty; expected an MJCF model (<mujoco> ... </mujoco>)"
    line = re.search(r"line (\d+)", text)
    flat = "; ".join(ln.strip() for ln in text.splitlines() if ln.strip())
    if line:
        return f"{path}:{line.group(1)}: {flat}"
    return f"{path}: {flat}"


def load_model(name_or_path: str | os.PathLike) -> tuple[mujoco.MjModel, str]:
    """Compile a bundled model (by name) or an MJCF file (by path).

    Parameters
    ----------
    name_or_path : str or path
        ``"free_body"``, ``"quadrotor"``, ... (see :func:`list_models`) or a path to an MJCF
        file (or to a model folder holding ``<folder>.xml``).

    Returns
    -------
    model : mujoco.MjModel
        The compiled model; its :class:`mujoco.MjSpec` is available via :func:`spec_for`.
    name : str
        The bundled name, or the file's stem for a path.

    Raises
    ------
    ModelError
        Missing file, unknown name, malformed MJCF (MuJoCo's message with file and line), or
        a model with no degree of freedom (nothing would move).
    """
    path = model_path(name_or_path)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        model = spec.compile()
    except (ValueError, RuntimeError) as e:
        raise ModelError(_mujoco_message(path, e)) from None
    bundled = _bundled()
    name = next((n for n, p in bundled.items() if p.resolve() == path.resolve()), None)
    if name is None:
        # models/<name>/scene.xml -> "<name>_scene"; any other file -> its stem
        name = f"{path.parent.name}_scene" if path.stem == "scene" else path.stem
    check_movable(model, str(path))
    remember_spec(model, spec)
    return model, name


def load_model_string(xml: str, name: str = "model") -> tuple[mujoco.MjModel, str]:
    """Compile MJCF from a string (tests, recordings). Same errors as :func:`load_model`."""
    try:
        spec = mujoco.MjSpec.from_string(xml)
        model = spec.compile()
    except (ValueError, RuntimeError) as e:
        raise ModelError(_mujoco_message(Path(f"<{name}>"), e)) from None
    check_movable(model, name)
    remember_spec(model, spec)
    return model, name


def check_movable(model: mujoco.MjModel, where: str) -> None:
    """Raise :class:`ModelError` if the model has no degree of freedom."""
    if model.nv == 0:
        raise ModelError(f"{where}: the model has no moving body (no joints, nv = 0); "
                         "add a <freejoint/> or a <joint> to a body to simulate it")


def remember_spec(model: mujoco.MjModel, spec: mujoco.MjSpec) -> None:
    """Associate the spec a model was compiled from with the model (see :func:`spec_for`)."""
    for k in [k for k, (r, _) in _SPECS.items() if r() is None]:
        del _SPECS[k]
    _SPECS[id(model)] = (weakref.ref(model), spec)


def spec_for(model: mujoco.MjModel) -> mujoco.MjSpec | None:
    """The :class:`mujoco.MjSpec` ``model`` was compiled from by this module, else None."""
    entry = _SPECS.get(id(model))
    if entry is None or entry[0]() is not model:
        return None
    return entry[1]


def first_keyframe(model: mujoco.MjModel) -> str | None:
    """The name of the model's first keyframe (bundled models put their showcase state
    first: ``free_body``'s ``spin_intermediate``), or None without keyframes."""
    if model.nkey == 0:
        return None
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_KEY, 0) or None
