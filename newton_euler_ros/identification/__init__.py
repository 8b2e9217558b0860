"""
Make the model match the real robot: the regressor, base parameters and identification.

ROS-free. ``scipy`` (base parameters, filtering, excitation) and ``cvxpy`` with ``clarabel``
(``method='consistent'``) are the optional extra ``identification`` and are imported only by
the functions that need them. The maths: doc/equations.md §11.

Typical use::

    from newton_euler_ros import identification as ident
    result = ident.identify(prior, samples, method='consistent')
    result.model, result.base, result.std, result.nrmse, result.condition_number

Chunked or parallel data (many files, many machines): reduce every part to
:class:`NormalEquations` with :func:`normal_equations` (same ``base`` everywhere), add them
(``a + b``, or ``sum(parts)``) and solve once with :func:`identify_from_normal_equations`.
"""

from .base import base_parameters
from .base import BaseParameters
from .base import identified_columns
from .excitation import excitation_trajectory
from .excitation import ExcitationTrajectory
from .normal import as_samples
from .normal import normal_equations
from .normal import NormalEquations
from .normal import predict
from .normal import Samples
from .payload import identify_payload
from .payload import PayloadError
from .payload import PayloadEstimate
from .preparation import prepare
from .regressor import model_from_parameter_vector
from .regressor import parameter_names
from .regressor import parameter_vector
from .regressor import regressor
from .solve import IdentificationResult
from .solve import identify
from .solve import identify_from_normal_equations

__all__ = [
    'BaseParameters',
    'ExcitationTrajectory',
    'IdentificationResult',
    'NormalEquations',
    'PayloadError',
    'PayloadEstimate',
    'Samples',
    'as_samples',
    'base_parameters',
    'excitation_trajectory',
    'identified_columns',
    'identify',
    'identify_from_normal_equations',
    'identify_payload',
    'model_from_parameter_vector',
    'normal_equations',
    'parameter_names',
    'parameter_vector',
    'predict',
    'prepare',
    'regressor',
]
