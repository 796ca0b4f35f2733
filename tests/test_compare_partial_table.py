"""`cohesive compare` on a user's table without phi, e or alpha: it ranks the laws it can evaluate and lists
the others (Gu needs phi, Mandal needs alpha or e) with the reason, instead of failing (docs/table.md)."""
import numpy as np

from cohesive.cli import main
from rheology.synthetic import synthetic_table


def test_compare_ranks_the_laws_it_can_evaluate_and_names_the_others(tmp_path, capsys):
    table = synthetic_table("macaulay", dict(b=0.3, I_1=0.04), I=np.geomspace(0.005, 0.3, 6),
                            C=[0.0, 5.0, 20.0, 40.0], K=[1e-3], noise=0.01, seed=1)
    table = table.drop(columns=[c for c in ("phi", "phi_err", "e", "alpha") if c in table.columns])
    path = tmp_path / "user.csv"
    table.to_csv(path, index=False)
    assert main(["compare", str(path), "--folds", "3"]) == 0
    text = capsys.readouterr().out.lower()
    for law in ("macaulay", "rognon", "roy", "berger"):
        assert law in text
    lines = {law: [line for line in text.splitlines() if law in line] for law in ("gu", "mandal")}
    assert any("phi" in line for line in lines["gu"])
    assert any("alpha" in line or " e" in line for line in lines["mandal"])
