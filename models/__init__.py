"""MJCF model folders of the testbed (data only; one folder per model)."""

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent


def model_path(name: str, filename: str | None = None) -> Path:
    """Path of ``models/<name>/<filename>`` (default ``<name>.xml``), with a clear error if missing."""
    folder = MODELS_DIR / name
    path = folder / (filename or f"{name}.xml")
    if not path.exists():
        known = sorted(p.name for p in MODELS_DIR.iterdir() if p.is_dir() and not p.name.startswith("_"))
        raise FileNotFoundError(f"model file {path} not found; known model folders: {', '.join(known)}")
    return path
