"""Studies built on the analyses: friction characteristics and the paper's friction studies."""

from .characteristics import FrictionCharacteristics, characteristics
from .friction_families import STUDIES, study_family
from .friction_study import StudyResult, run_study

__all__ = ["STUDIES", "FrictionCharacteristics", "StudyResult", "characteristics",
           "run_study", "study_family"]
