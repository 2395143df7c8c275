from glob import glob

from setuptools import setup

package_name = "rz_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.yaml")),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="rz maintainers",
    maintainer_email="maintainers@rz.invalid",
    description="The rz command, launch and parameter files",
    license="Apache-2.0",
    entry_points={"console_scripts": ["rz = rz_bringup.cli:main", "composed = rz_bringup.composed:main"]},
)
