"""The biaxial test as a geomechanics lab (STUDY section 10): failure envelope, critical state,
fabric and strain localisation.

Leaf modules (numpy, scipy and pandas only, no other part of the pipeline): ``envelope``,
``critical_state``, ``fabric``, ``localisation``. ``sweep`` reads run stores and builds the
pressure-sweep scenes with them.
"""
