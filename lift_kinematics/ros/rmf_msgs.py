"""Open-RMF's lift messages (package ``rmf_lift_msgs``), imported only when the node speaks RMF.

A full ROS 2 install provides them as ``ros-jazzy-rmf-lift-msgs``; for ROS 2 from PyPI,
``tools/setup.sh`` builds ``third_party/rmf_lift_msgs`` (the same definitions, so the same type
hashes) into ``.venv`` when none is importable. Nothing else of the project needs them, so this
module imports them only when asked to.
"""

# Why the node cannot speak RMF, and how to get the messages: one line, for its log.
MISSING_RMF_LIFT_MSGS = (
    'rmf_lift_msgs is not importable (needed with rmf_lift_name set): with a full ROS 2 install '
    'install ros-jazzy-rmf-lift-msgs; with ROS 2 from PyPI run tools/setup.sh, which builds it '
    'into .venv')

# The modules whose absence means the package is missing (any other import error is a broken
# install of it, and is raised as it is).
_PACKAGE_MODULES = ('rmf_lift_msgs', 'rmf_lift_msgs.msg')


class RmfLiftMsgsMissing(ImportError):
    """``rmf_lift_msgs`` is not installed; the message says how to get it."""


def import_rmf_lift_msgs():
    """Import and return RMF's lift message types ``(LiftRequest, LiftState)``.

    Raises :class:`RmfLiftMsgsMissing` (an ImportError whose message is
    :data:`MISSING_RMF_LIFT_MSGS`, chained to the original error) when the package is missing.
    """
    try:
        from rmf_lift_msgs.msg import LiftRequest, LiftState
    except ModuleNotFoundError as error:
        if error.name not in _PACKAGE_MODULES:
            raise
        raise RmfLiftMsgsMissing(MISSING_RMF_LIFT_MSGS, name=error.name) from error
    return LiftRequest, LiftState
