"""The bench reports what noise costs as a ratio to the clean pathway (figures, not timings)."""

from pathlib import Path

from devstages.bench.runner import DEFAULT_CURRICULA, noise_ratios


def test_realistic_profile_is_benched_and_its_cost_is_a_ratio():
    assert {"pathway_realistic.yaml", "pathway_noisiest.yaml"} <= set(DEFAULT_CURRICULA)
    ratios = noise_ratios({"pathway_run_wall_s": 40.0, "pathway_realistic_run_wall_s": 60.0,
                           "pathway_run_cpu_s": 30.0, "pathway_realistic_run_cpu_s": 36.0})
    assert ratios == {"pathway_realistic_over_pathway_wall_ratio": 1.5,
                      "pathway_realistic_over_pathway_cpu_ratio": 1.2}
    assert noise_ratios({"pathway_run_wall_s": 40.0}) == {}
    assert noise_ratios({"pathway_run_cpu_s": 30.0, "pathway_noisiest_run_cpu_s": 45.0}) == \
        {"pathway_noisiest_over_pathway_cpu_ratio": 1.5}


def test_curricula_only_skips_the_layers_figures(monkeypatch):
    from devstages.bench import runner

    from devstages.bench.results_file import new_group, reported

    def measured(path, seeds, workers):
        timed.append(path)
        group = new_group("c", {"kind": "curriculum"})
        group["figures"]["pathway_cpu_s"] = reported(1.0, 0, "c")
        return group

    timed, asked = [], []
    monkeypatch.setattr(runner, "measure_curriculum", measured)
    monkeypatch.setattr(runner.importlib, "import_module", lambda name: asked.append(name))
    figures = runner.collect(Path("configs/pathway.yaml"), areas=False)
    assert timed == [Path("configs/pathway.yaml")] and asked == []
    assert figures["pathway_cpu_s"] == 1.0
