"""Plan recognition front end (ch. 3): trajectory types, target objects, the per-frame pipeline.

torch is needed only to train (:meth:`TrajectoryTypeClassifier.fit`) and for the batch
:meth:`TrajectoryTypeClassifier.predict`; importing this package does not import it.
"""

from hrc.recognition.features import FeatureStream, sequence_features
from hrc.recognition.lstm import TrajectoryTypeClassifier
from hrc.recognition.pipeline import Estimate, Pipeline
from hrc.recognition.target import TargetEstimator, transition_models

__all__ = [
    "TrajectoryTypeClassifier",
    "TargetEstimator",
    "Pipeline",
    "Estimate",
    "FeatureStream",
    "sequence_features",
    "transition_models",
]
