"""The ISD seat-suspension application: models, road, comfort, synthesis, optimisation."""
__version__ = "0.1.0"
