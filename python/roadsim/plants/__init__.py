"""Test plants besides the default `roadsim.plant.VehiclePlant`.

- `brush`: compact car, brush (Fiala) tire with μ scaling only the peak, relaxation length,
  rear-wheel drive without wheel-spin states, lagged load transfer, cascaded SbW controller.
"""
