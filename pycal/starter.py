"""`pycal init`: a commented study for a user's own tests, to fill in.

The study is written from `templates/init/study.yaml.j2` (a subfolder: no deck renders it, so
it is not in the run key). As written it is a shipped study that is known to calibrate:
decks/c35's (splitting alone) or decks/c35-joint's without its predictions (splitting and
compression); each value the user must replace says "your lab", and each choice pycal cannot
make names its default, why, and the page that explains it. `--small` writes decks/quick's
study instead: a small twin with a known truth, to try the whole pipeline in about a minute.
"""

from __future__ import annotations

from pathlib import Path

import jinja2

from .render import SHIPPED_TEMPLATES
from .study import NAME_PATTERN, StudyError

TEMPLATE = "init/study.yaml.j2"
SMALL_TWIN = SHIPPED_TEMPLATES.parent / "decks" / "quick" / "study.yaml"


def study_text(name: str, path: str, compression: bool) -> str:
    """The commented study, as `pycal init` writes it."""
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(SHIPPED_TEMPLATES)),
                             undefined=jinja2.StrictUndefined, trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True, autoescape=False)
    return env.get_template(TEMPLATE).render(name=name, path=path, compression=compression)


def small_text(name: str) -> str:
    """decks/quick's study under `name`, said to be a twin to try the pipeline on."""
    lines = SMALL_TWIN.read_text().splitlines(keepends=True)
    at = next(k for k, line in enumerate(lines) if line.startswith("name: "))
    return (f"# {name}: decks/quick's study, written by `pycal init --small`: a twin with a "
            "known truth,\n# to try the pipeline on in about a minute before your own "
            "(`pycal init`).\n#\n" + "".join(lines[:at]) + f"name: {name}\n"
            + "".join(lines[at + 1:]))


def write_study(path: Path, name: str | None, compression: bool, force: bool,
                small: bool = False) -> Path:
    """Write the study to `path` (refused when it exists, unless `force`, or when the name is
    not a study name); returns the path."""
    name = name or (path.parent.name if path.name == "study.yaml" else path.stem)
    if not NAME_PATTERN.match(name):
        raise StudyError(path, "name", f"{name!r}: a study's name must be 1-64 characters of "
                                       "letters, digits, '_', '.', '-' (give --name)")
    if path.exists() and not force:
        raise StudyError(path, "file", "exists: pycal init writes a new study (--force "
                                       "overwrites it)")
    text = small_text(name) if small else study_text(name, str(path), compression)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path
