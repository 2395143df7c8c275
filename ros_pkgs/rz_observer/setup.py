from setuptools import setup

package_name = "rz_observer"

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
    description="The observer node",
    license="Apache-2.0",
    entry_points={"console_scripts": ["observer = rz_observer.observer_node:main",
                                      "vehicle_observer = rz_observer.vehicle_observer_node:main"]},
)
