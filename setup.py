from setuptools import find_packages, setup

EXTRAS = {
    "test": ["pytest", "pytest-timeout"],
    "bench": ["stable-baselines3==2.9.*", "sb3-contrib"],
    "loggers": ["tensorboard", "wandb", "mlflow"],
    "video": ["imageio", "imageio-ffmpeg"],
    "distributed": ["ray==2.61.0"],  # TorchRL's Ray collectors (--backend ray)
}

setup(
    name="torchrl-rlingua",
    version="0.1.0",
    description="RLingua on TorchRL: LLM-written controllers that make TD3 cheaper on robot manipulation",
    long_description=open("README.md").read() if __import__("os").path.exists("README.md") else "",
    long_description_content_type="text/markdown",
    packages=find_packages(include=["torchrl_rlingua", "torchrl_rlingua.*"]),
    package_data={"torchrl_rlingua.llm": ["README.md", "tasks/*.toml", "tasks/README.md", "families/*.toml",
                                          "dialogues/*.json"],
                  "torchrl_rlingua.train": ["presets/*.toml"]},
    python_requires=">=3.11",
    install_requires=[
        # A plain "torch" pulls a multi-GB CUDA build; 2.13.0 is the CPU wheel this project is tested on.
        "torch==2.13.0",
        "torchrl==0.15.*",
        "tensordict==0.15.*",
        "gymnasium>=1.0,<2",
        "panda-gym==3.0.7",
        "pybullet==3.2.7",
        # mujoco >= 3.12 breaks robosuite 1.5.2 and gymnasium-robotics; 3.11 removed MjData.qM.
        "mujoco==3.3.7",
        "robosuite==1.5.2",
        "gymnasium-robotics",
        "tqdm",
        "matplotlib",
        "openai>=1.0",
    ],
    extras_require={**EXTRAS, "all": sorted({r for reqs in EXTRAS.values() for r in reqs})},
    entry_points={"console_scripts": ["rlingua = torchrl_rlingua.cli:main"]},
)
