"""Where the project's data folders are (models, scenes, PDDL files)."""

from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent
MODELS_DIR = PROJECT_ROOT / "models"
DIAGRAMS_DIR = PROJECT_ROOT / "diagrams"
PLANNERS_DIR = PROJECT_ROOT / "planners"
PACKAGE_XML = PROJECT_ROOT / "package.xml"
