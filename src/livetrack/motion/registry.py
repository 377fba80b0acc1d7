"""The registry of background models: one line per method.

``MODELS.build("kde", samples=30)`` builds a model; ``livetrack methods`` lists
every entry with its documented parameters.  Options that work with any model
(shadow suppression, illumination compensation, scene-cut re-learning) are
applied by :func:`build_model`.
"""

from __future__ import annotations

from typing import Any

from livetrack.registry import Registry

MODELS = Registry("background model")

_M = "livetrack.motion"
MODELS.add("framediff", f"{_M}.frame_difference:FrameDifference", "two-frame differencing")
MODELS.add("framediff3", f"{_M}.frame_difference:ThreeFrameDifference", "three-frame differencing")
MODELS.add("gaussian", f"{_M}.running_gaussian:RunningGaussian", "running Gaussian average with colour confidence map")
MODELS.add("gradient", f"{_M}.gradient:GradientModel", "Sobel magnitude / orientation background model")
MODELS.add("gaussian_gradient", f"{_M}.gradient:ColorGradientFusion", "colour confidence fused with gradient confidence")
MODELS.add("median", f"{_M}.temporal_median:ApproximateMedian", "streaming approximate temporal median")
MODELS.add("wiener", f"{_M}.wiener:WienerPredictor", "per-pixel linear prediction (Wallflower)")
MODELS.add("kde", f"{_M}.kde:KernelDensity", "non-parametric kernel density (Elgammal et al.)")
MODELS.add("mog", f"{_M}.mog:MixtureOfGaussians", "mixture of Gaussians (Stauffer & Grimson)")
MODELS.add("flow", f"{_M}.optical_flow:FarnebackFlow", "Farneback optical-flow magnitude mask")
MODELS.add("kestrel", f"{_M}.kestrel:Kestrel", "livetrack's own sample-based model with pixel-level feedback (real-time preset)")
MODELS.add("kestrel_best", f"{_M}.kestrel:KestrelBest", "Kestrel at full resolution, 20 samples (accurate preset)")
MODELS.add("mog2", f"{_M}.opencv_models:OpenCVMOG2", "OpenCV MOG2 (peer)")
MODELS.add("knn", f"{_M}.opencv_models:OpenCVKNN", "OpenCV KNN (peer)")
MODELS.add("cnt", f"{_M}.opencv_models:OpenCVCNT", "OpenCV contrib CNT (peer)")
MODELS.add("gsoc", f"{_M}.opencv_models:OpenCVGSOC", "OpenCV contrib GSOC (peer)")

#: what ``livetrack detect`` uses without ``--method``
DEFAULT_MODEL = "kestrel"


def build_model(
    name: str,
    *,
    shadows: bool = False,
    illumination: bool = False,
    scene_cut: bool = False,
    **params: Any,
):
    """Build background model ``name`` and wrap it in the requested options.

    Parameters
    ----------
    name : str
        Registry name (see ``livetrack methods``).
    shadows : bool
        Mark shadow pixels 127 with the HSV rule of Cucchiara et al. (2003).
    illumination : bool
        Compensate global brightness changes before the model sees the frame.
    scene_cut : bool
        Re-learn the background after a cut or sudden lighting jump detected by
        the global inter-frame difference (Nagasaka & Tanaka, 1992).
    **params
        Parameters of the model itself.
    """
    from livetrack.params import check_value

    for key, value in (("shadows", shadows), ("illumination", illumination),
                       ("scene_cut", scene_cut)):
        check_value(f"background model {name!r}", key, value, bool)
    model = MODELS.build(name, **params)
    if illumination:
        from livetrack.motion.illumination import IlluminationCompensation

        model = IlluminationCompensation(model)
    if shadows:
        from livetrack.motion.shadow import ShadowSuppression

        model = ShadowSuppression(model)
    if scene_cut:
        from livetrack.motion.scene_change import SceneCutReset

        model = SceneCutReset(model)
    return model
