"""Studies run on the simulator: the validation study of the measures against MuJoCo
(:mod:`talon.studies.validation`, ``talon validate``) and the force-distribution check of a
contact model (:mod:`talon.studies.contact_check`, ``talon check-contacts``).

The validation study needs the optional libraries of the ``study`` extra (Dask, matplotlib; see
:mod:`talon.studies.extra`); the contact check needs only the core install. Importing this
package imports neither.
"""
