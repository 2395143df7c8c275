from setuptools import setup

package_name = "rz_bridge"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/layouts", ["layouts/rz_corners.json", "layouts/rz_vehicle.json"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="rz maintainers",
    maintainer_email="maintainers@rz.invalid",
    description="Foxglove WebSocket bridge of the live graph",
    license="Apache-2.0",
    entry_points={"console_scripts": ["bridge = rz_bridge.bridge_node:main"]},
)
