"""The agent from Python: households and episodes as the command line makes them."""

import pytest

from cocotamp import agent


def test_a_household_and_an_oracle_episode_in_the_paper_setup():
    house = agent.household("4/8", seed=3, setup="paper")
    assert house["params"]["geometry"] == "paper"
    assert len(house["rooms"]) == 4 and all(len(r["surfaces"]) == 2 for r in house["rooms"])
    record = agent.episode("4/8", seed=3, method="oracle", setup="paper")
    assert record["result"]["success"]
    assert record["target"] == house["target"]
    assert record["setup"] == "paper" and record["method"]["name"] == "oracle"
    # The same request replays the same episode.
    again = agent.episode("4/8", seed=3, method="oracle", setup="paper")
    assert again["result"]["steps"] == record["result"]["steps"]


def test_overrides_and_mistakes():
    record = agent.episode("4/8", seed=1, method="baseline", setup="realistic",
                           overrides={"belief.particles.count": 500}, max_replans=0)
    assert record["episode"]["belief"]["particles"]["count"] == 500
    assert "oracle" in agent.methods()
    with pytest.raises(ValueError, match="method"):
        agent.episode("4/8", method="magic")
    with pytest.raises(ValueError, match="motion.resolution"):
        agent.episode("4/8", overrides={"motion.resolution": 0.0})
    with pytest.raises(ValueError, match="layout"):
        agent.household("4x8")
