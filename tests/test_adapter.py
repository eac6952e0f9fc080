import pytest
import torch

from sda.models.adapter import Adapter


@pytest.mark.parametrize("history", [1, 5, 20, 50])
def test_adapter_shapes(history):
    psi = Adapter(history, feature_dim=32, latent_dim=128, width=16, depth=2)
    z_hat = psi(torch.rand(7, history, 32), torch.rand(7, history, 2))
    assert z_hat.shape == (7, 128)
    assert psi(torch.rand(3, 4, history, 32), torch.rand(3, 4, history, 2)).shape == (3, 4, 128)


def test_adapter_mixes_time():
    torch.manual_seed(0)
    psi = Adapter(5, feature_dim=4, latent_dim=3, width=8, depth=1)
    feats, acts = torch.rand(1, 5, 4), torch.rand(1, 5, 2)
    base = psi(feats, acts)
    changed = feats.clone()
    changed[0, 0] += 1.0  # only the oldest step
    assert not torch.allclose(psi(changed, acts), base)


def test_adapter_rejects_a_wrong_history():
    psi = Adapter(5, feature_dim=4)
    with pytest.raises(ValueError, match="histories of 5 steps"):
        psi(torch.rand(2, 4, 4), torch.rand(2, 4, 2))
