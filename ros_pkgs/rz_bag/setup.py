from setuptools import setup

package_name = "rz_bag"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="rz maintainers",
    maintainer_email="maintainers@rz.invalid",
    description="rosbag2 v9 MCAP recorder, writer and reader",
    license="Apache-2.0",
    entry_points={"console_scripts": ["recorder = rz_bag.recorder_node:main", "player = rz_bag.player_node:main"]},
)
