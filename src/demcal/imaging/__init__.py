"""Layer 1': photos and frame sequences -> angle of repose and rebound heights.

Function-first, scikit-image style: ``load_image`` -> ``segment_pile`` -> ``pile_profile``
-> :func:`demcal.measurements.repose.fit_flank` (the fit simulated piles use too), wrapped
by :func:`demcal.imaging.angle.measure_repose_angle`. Rebound tracking lives in
:mod:`demcal.imaging.rebound`. No plotting here except :mod:`demcal.imaging.overlay`, which
draws check images with scikit-image.
"""
