"""Heavy dependencies stay lazy: `import hiddenprops` and `hiddenprops measure` load no torch or
transformers (and `import hiddenprops` not even scipy or python-can)."""

import subprocess
import sys


def run(code):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout


def test_import_is_light():
    out = run("import sys, hiddenprops; print(sorted(m for m in ('torch', 'transformers', 'scipy', "
              "'can', 'soundfile', 'cantools', 'pybullet', 'ray') if m in sys.modules))")
    assert out.strip() == "[]"


def test_measure_loads_no_torch(samples, sample_calibration):
    out = run(
        "import sys\n"
        "from hiddenprops.cli import main\n"
        f"try:\n    main(['measure', {str(samples)!r}, '-c', {str(sample_calibration)!r}, '--json'])\n"
        "except SystemExit as e:\n    assert e.code in (0, None), e.code\n"
        "print('HEAVY', sorted(m for m in ('torch', 'transformers', 'peft', 'pybullet', 'librosa') "
        "if m in sys.modules))\n")
    assert "HEAVY []" in out
    assert '"box1"' in out


def test_listing_planners_and_rule_based_planning_load_no_torch(tmp_path):
    obs = tmp_path / "obs.json"
    obs.write_text('[{"box": "a", "weight_kg": 1.0}, {"box": "b", "weight_kg": 2.0}]')
    out = run(
        "import sys\n"
        "from hiddenprops.cli import main\n"
        "for args in (['planners'], ['plan', %r, '-p', 'weight']):\n"
        "    try:\n        main(args)\n"
        "    except SystemExit as e:\n        assert e.code in (0, None), e.code\n"
        "print('HEAVY', sorted(m for m in ('torch', 'transformers', 'peft') if m in sys.modules))\n"
        % str(obs))
    assert "HEAVY []" in out
    assert "stack b, stack a" in out


def test_cli_and_sim_help_load_no_pybullet_or_ray():
    out = run(
        "import sys\n"
        "from hiddenprops.cli import main\n"
        "for args in (['--help'], ['sim', '--help'], ['dataset', 'build', '--help']):\n"
        "    try:\n        main(args)\n"
        "    except SystemExit as e:\n        assert e.code in (0, None), e.code\n"
        "import hiddenprops.sim.scene, hiddenprops.sim.orders, hiddenprops.sim.dataset\n"
        "print('HEAVY', sorted(m for m in ('pybullet', 'ray', 'torch') if m in sys.modules))\n")
    assert "HEAVY []" in out
    assert "orders" in out and "--preference" in out
