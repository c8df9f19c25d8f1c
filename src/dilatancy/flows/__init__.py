"""The flows: coordinates, walls, conditions and balances of steady shear flows (plane and
annular shear), and their staged solve (:mod:`dilatancy.flows.steady_shear`).

The data flow one way: :mod:`dilatancy.rheology` states the model, a flow states its geometry
and conditions and declares problems for :mod:`dilatancy.solvers` (which never imports
flows), and :mod:`dilatancy.solution` wraps the results.
"""
