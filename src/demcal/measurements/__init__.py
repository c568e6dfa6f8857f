"""Layer 1: laboratory measurements as typed records, their statistics and calculators.

No simulation and no images here; :mod:`demcal.measurements.repose` holds the single
profile -> line -> angle fit shared by photographed and simulated piles.
"""
