"""The reader of the committed modelDescription.xml agrees with the built FMU and the estimator."""
from roadsim import model_description as md


def test_committed_interface_is_the_built_fmus(fmu_path):
    # Python takes its defaults and I/O names from the committed file; the FMU must expose
    # exactly the same (a stale committed file would silently mislead the plant and driver).
    assert md.inputs() == md.inputs(fmu_path)
    assert md.outputs() == md.outputs(fmu_path)
    assert md.parameter_defaults() == md.parameter_defaults(fmu_path)


def test_reader_types_and_boolean_defaults():
    # Inputs are Reals (the driver sets them with setReal); Boolean starts map to 1.0 / 0.0.
    by_name = {v.name: v for v in md.variables()}
    assert all(by_name[n].type == "Real" for n in md.inputs())
    bools = [v for v in md.variables() if v.causality == "parameter" and v.type == "Boolean"]
    assert bools, "the interface has Boolean parameters"
    d = md.parameter_defaults()
    assert all(d[v.name] == (1.0 if v.start == "true" else 0.0) for v in bools)
    assert all(isinstance(v, float) for v in d.values())
