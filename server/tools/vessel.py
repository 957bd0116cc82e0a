"""build_vessel: a tube along a 3D curve (vessels, cables, handles) with taper and sections."""

from __future__ import annotations

from blender_bridge.contracts.vessel import BuildVesselArgs

from ..models import ObjectResult, summarize
from .base import Output, ToolEnv, tool

GROUP = "kinematic"


@tool("build_vessel", BuildVesselArgs, ObjectResult, title="Build vessel (tube along a curve)")
def build_vessel(env: ToolEnv, args: BuildVesselArgs) -> Output:
    """Sweep a circle or custom section along a 3D spine (points or a curve object's name).

    Parallel-transport frames (double reflection, Wang et al. 2008) never flip on straight
    runs or twist on helices. Taper with `radii`; close loops with `closed`. The spine may be
    a .npy/.csv/.ply file under the output or import directory (up to 1,000,000 points).
    Returns the object's name and its measured mesh statistics (watertight when capped or
    closed).
    """
    result, _ = env.call("build_vessel", args)
    obj = ObjectResult.model_validate(result)
    return Output(obj, summarize(obj))
