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


def test_a_bfloat16_adapter_keeps_float32_weights_and_z_hat():
    """stage2.adapter_precision=bfloat16: the same weights give z_hat within bfloat16's
    rounding of the float32 one, as float32, and float32 gradients; a name outside the
    table is refused by the config."""
    from sda.models.config import Stage2Config
    torch.manual_seed(0)
    exact = Adapter(20, feature_dim=32, latent_dim=16, width=32, depth=2, precision="float32")
    fast = Adapter(20, feature_dim=32, latent_dim=16, width=32, depth=2, precision="bfloat16")
    fast.load_state_dict(exact.state_dict())
    feats, acts = torch.rand(64, 20, 32), torch.rand(64, 20, 2)
    reference, z_hat = exact(feats, acts), fast(feats, acts)
    assert z_hat.dtype == torch.float32 and z_hat.shape == reference.shape == (64, 16)
    assert not torch.equal(z_hat, reference)  # bfloat16 arithmetic did run
    torch.testing.assert_close(z_hat, reference, rtol=0.05, atol=0.05)
    z_hat.pow(2).sum().backward()
    assert all(p.dtype == torch.float32 and p.grad is not None and p.grad.dtype == torch.float32
               for p in fast.parameters())
    with pytest.raises(ValueError, match="stage2.adapter_precision"):
        Stage2Config(adapter_precision="half")
